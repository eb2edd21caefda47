"""Rest-to-rest straight rolls along geodesics, composed into a reconfiguration (Bai, Svinin and
Yamamoto 2018): the kinematics of the triangle baseline.

A straight roll of length s [m] in the ground direction beta [rad] without spin turns the shell
by s / Rs about the horizontal axis z x d, d = (cos beta, sin beta, 0): the contact point runs
along a great circle of the shell. A sequence of such legs moves the centre by sum s_i d_i and
turns the shell by the product of the legs' rotations (world axes, the last on the left). Three
legs closing a spherical triangle of area A on the shell turn it by A / Rs^2 about the vertical:
the octant (three quarter circumferences, right angles) by pi / 2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rotations import quat_mul_np


@dataclass(frozen=True)
class Leg:
    """A straight roll: ground direction ``beta`` [rad], length ``s`` [m] (>= 0)."""

    beta: float
    s: float

    def quaternion(self, Rs: float) -> np.ndarray:
        """The leg's rotation (4,) (w, x, y, z), world axes: angle s / Rs about z x d."""
        a = self.s / Rs
        return np.array([np.cos(a / 2), -np.sin(self.beta) * np.sin(a / 2), np.cos(self.beta) * np.sin(a / 2), 0.0])


def compose(legs: list[Leg], Rs: float, q0: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """(centre displacement (2,) [m], attitudes (4,) after each leg, from q0) of a leg sequence."""
    dp, q, out = np.zeros(2), np.asarray(q0, dtype=float), []
    for leg in legs:
        dp = dp + leg.s * np.array([np.cos(leg.beta), np.sin(leg.beta)])
        q = quat_mul_np(leg.quaternion(Rs), q)
        out.append(q)
    return dp, out


def hanging_xi(legs: list[Leg], Rs: float, q0: np.ndarray, per_leg: int = 25) -> float:
    """The largest |xi| [rad] of a pendulum hanging straight down along the legs (sampled):
    xi = -asin(R[2, 1]), the body y axis's height; at |xi| = pi / 2 (motor 1's axis vertical)
    the full model is singular, which its NLPs guard against (collocation's ``xi_guard``)."""
    from .rotations import quat_matrix_np

    q, worst = np.asarray(q0, dtype=float), 0.0
    for leg in legs:
        for f in np.linspace(0.0, 1.0, per_leg):
            R = quat_matrix_np(quat_mul_np(Leg(leg.beta, f * leg.s).quaternion(Rs), q))
            worst = max(worst, abs(float(np.arcsin(np.clip(R[2, 1], -1.0, 1.0)))))
        q = quat_mul_np(leg.quaternion(Rs), q)
    return worst


def plan_legs(
    dp: np.ndarray,
    q0: np.ndarray,
    q_T: np.ndarray,
    Rs: float,
    n_legs: int = 3,
    starts: int = 64,
    seed: int = 0,
    xi_max: float = 1.0,
) -> list[Leg]:
    """The shortest sequence of ``n_legs`` geodesic legs (of those found from ``starts`` seeded
    starts) that moves the centre by ``dp`` (2,) [m] and turns the shell from q0 to q_T (either
    sign), of those whose hanging pendulum keeps |xi| <= xi_max [rad] (:func:`hanging_xi`; none:
    the one with the least |xi|); ValueError when none meets them to 1e-10."""
    from scipy.optimize import least_squares

    q_T = np.asarray(q_T, dtype=float)

    def residual(z: np.ndarray) -> np.ndarray:
        legs = [Leg(z[2 * i], z[2 * i + 1]) for i in range(n_legs)]
        d, qs = compose(legs, Rs, q0)
        q = qs[-1]
        sign = 1.0 if q @ q_T >= 0 else -1.0
        return np.concatenate([d - dp, sign * q - q_T])

    rng = np.random.default_rng(seed)
    found: list[tuple[float, float, np.ndarray]] = []
    scale = max(float(np.hypot(*dp)), np.pi * Rs / 2)
    for _ in range(starts):
        z0 = np.empty(2 * n_legs)
        z0[0::2] = rng.uniform(-np.pi, np.pi, n_legs)
        z0[1::2] = rng.uniform(0.2, 1.5, n_legs) * scale
        lo = np.tile([-np.inf, 0.0], n_legs)
        sol = least_squares(residual, z0, bounds=(lo, np.inf), xtol=1e-13, ftol=1e-13, gtol=1e-13, max_nfev=400)
        if np.max(np.abs(sol.fun)) < 1e-10:
            legs = [Leg(sol.x[2 * i], sol.x[2 * i + 1]) for i in range(n_legs)]
            found.append((float(np.sum(sol.x[1::2])), hanging_xi(legs, Rs, q0), sol.x))
    if not found:
        raise ValueError(f"no sequence of {n_legs} geodesic legs reaches the target position and attitude")
    ok = [f for f in found if f[1] <= xi_max]
    z = min(ok, key=lambda f: f[0])[2] if ok else min(found, key=lambda f: f[1])[2]
    return [Leg(float(np.mod(z[2 * i] + np.pi, 2 * np.pi) - np.pi), float(z[2 * i + 1])) for i in range(n_legs)]


def leg_durations(legs: list[Leg], T: float) -> np.ndarray:
    """Durations [s] of the legs sharing the horizon T: proportional to sqrt(s), the time of a
    rest-to-rest quintic of equal peak acceleration."""
    w = np.sqrt([leg.s for leg in legs])
    out: np.ndarray = T * w / np.sum(w)
    return out


def legs_positions(p0: np.ndarray, legs: list[Leg], durations: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Ground positions (2, n) [m] at times t (n,) of the legs from p0 (2,), each rest to rest:
    the distance along a leg a quintic in time (zero speed and acceleration at both ends)."""
    pos = np.tile(np.asarray(p0, dtype=float)[:, None], (1, t.size))
    t_start, p = 0.0, np.asarray(p0, dtype=float)
    for leg, dur in zip(legs, durations):
        tau = np.clip((t - t_start) / dur, 0.0, 1.0)
        frac = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        d = np.array([np.cos(leg.beta), np.sin(leg.beta)])
        on = t >= t_start
        pos[:, on] = p[:, None] + leg.s * d[:, None] * frac[on]
        p, t_start = p + leg.s * d, t_start + dur
    return pos

"""Decision vector <-> torque-profile parameters (and the final time) for the GA.

One gene vector ``z`` (the GA's decision variables, each within [lower, upper]) decodes to the
parameter vector ``p`` of a :class:`~sphere_opt.core.torques.ControlLaw` (one profile per motor) and a
horizon ``T``. Every gene vector inside its bounds decodes to a valid profile, so the GA never
sees an invalid candidate:

* **Three-piece spline** (the paper's, circle problems), per motor [M0, t1, M1, t2, M2, Mf].
  The knot times must satisfy 0 < t1 < t2 < T. Two encodings (``knot_encoding``):

  - ``fractions`` (default), a reparametrisation: genes a1, a2 in [0, 1] with
    t1 = g + a1 (T - 3g) and t2 = t1 + g + a2 (T - g - t1 - g), where g is the minimum gap
    ``min_knot_gap`` [s]. Then g <= t1, t1 + g <= t2 <= T - g, for every gene value.
  - ``sorted``, the paper's own genes (t1, t2 in ``knot_time_bounds``, e.g. [0, 30] s), repaired
    on decoding: sort them, clip the smaller into [g, T - 2g], and the larger into
    [smaller + g, T - g].

* **Cubic spline** with K equally spaced knots on [0, T] (straight problems): genes are the knot
  values.

Torque values (M0, M1, M2, Mf or the knot values) take their gene bounds from ``tau_bounds``
(default: the problem's torque bounds). A torque fixed by a boundary condition on a report
quantity ``tau1``/``tau2`` at t = 0 or t = T (``problem.initial``, ``problem.terminal``, and
steady arrival's tau = 0) is *pinned* when ``pin_torque_conditions`` is set: the profile
parameter that equals the torque at that instant (M0 / the first knot at t = 0, Mf / the last
knot at t = T) is written, not searched. The boundary condition is still checked as a
constraint. With a free horizon the last gene is T in [T_min, T_max].

Knot values within bounds do not keep the curve within them: the spline can overshoot between
knots. With ``keep_in_bounds`` every decoded profile is shrunk, after its knot times are decoded,
into the problem's torque bounds ``bounds.tau`` (the constraint checked; not ``tau_bounds``, the
genes' box) over the whole of [0, T], exactly (:mod:`.torque_range`): knot values M become
A + s (M - A), A an anchor within bounds (the pinned values, the mid-bound elsewhere), s the
largest in [0, 1] that keeps the profile in bounds, times (1 - 1e-9). A profile already within
the bounds decodes as without the option (the same family: no in-bounds profile is lost), and
pinned values never move; a motor with no anchor within the bounds is left as decoded.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .guess import along_path
from .problem import Problem
from .torque_range import shrink_into_bounds, value_slots
from .torques import ControlLaw, CubicSpline, ThreePieceSpline, TorqueProfile
from .trajectory import Trajectory


@dataclass(frozen=True)
class EncodingSettings:
    """The settings an :class:`Encoding` needs (a subset of the GA Options).

    profile: ``three_piece`` or ``cubic_spline``. n_knots: cubic-spline knots K.
    knot_encoding: ``fractions`` or ``sorted``. min_knot_gap: g [s].
    tau_bounds: gene bounds of torque values [N m]. knot_time_bounds: gene bounds of t1, t2 [s]
    for ``sorted`` (default [0, T_max]). pin_torque_conditions, keep_in_bounds: see the module
    docstring.
    """

    profile: str
    n_knots: int = 8
    knot_encoding: str = "fractions"
    min_knot_gap: float = 0.5
    tau_bounds: tuple[float, float] | None = None
    knot_time_bounds: tuple[float, float] | None = None
    pin_torque_conditions: bool = True
    keep_in_bounds: bool = False


class Encoding:
    """Maps gene arrays Z (B, n_var) to parameters P (B, n_params) and horizons T (B,)."""

    def __init__(self, problem: Problem, s: EncodingSettings):
        self.problem, self.settings = problem, s
        motors = tuple(m.torque for m in problem.model.motors)
        self.motors = motors
        profiles: tuple[TorqueProfile, ...]
        if s.profile == "three_piece":
            profiles = tuple(ThreePieceSpline() for _ in motors)
        elif s.profile == "cubic_spline":
            profiles = tuple(CubicSpline(s.n_knots) for _ in motors)
        else:
            raise ValueError(f"unknown profile {s.profile!r}; choose three_piece or cubic_spline")
        self.law = ControlLaw(profiles)
        h = problem.horizon
        self.free_T = bool(h.free)
        self.T_fixed = None if h.free else float(h.T)
        T_max = float(h.T_max if h.free else h.T)
        self.T_min = float(h.T_min if h.free else h.T)
        if 3 * s.min_knot_gap >= self.T_min and s.profile == "three_piece":
            raise ValueError(f"min_knot_gap {s.min_knot_gap} s is too large for a horizon of {self.T_min} s")
        tau_lo, tau_hi = s.tau_bounds if s.tau_bounds is not None else problem.bounds.tau
        kt_lo, kt_hi = s.knot_time_bounds if s.knot_time_bounds is not None else (0.0, T_max)

        # pinned torque values: parameter index -> value
        pins: dict[int, float] = {}
        if s.pin_torque_conditions:
            term = problem.terminal_conditions()
            for k, name in enumerate(motors):
                first, last = self._value_slots(k)
                if name in problem.initial:
                    pins[first] = float(problem.initial[name])
                if name in term:
                    pins[last] = float(term[name])
        self.pins = pins
        if s.keep_in_bounds:
            lo_b, hi_b = (float(v) for v in problem.bounds.tau)
            if not (np.isfinite(lo_b) and np.isfinite(hi_b) and lo_b < hi_b):
                raise ValueError(f"keep_in_bounds needs finite torque bounds lo < hi, got {[lo_b, hi_b]}")
            for pr in profiles:
                value_slots(pr)  # a profile it cannot bound raises here, not in the search
            self.keep_bounds = (lo_b, hi_b)

        names, lo, hi, kinds = [], [], [], []  # kinds: ("p", index) or ("frac1"/"frac2"/"time", index) or ("T",)
        offset = 0
        for k, pr in enumerate(profiles):
            for j, pname in enumerate(pr.param_names):
                idx = offset + j
                if idx in pins:
                    continue
                if s.profile == "three_piece" and pname in ("t1", "t2"):
                    if s.knot_encoding == "fractions":
                        names.append(f"u{k}.{pname}_frac")
                        lo.append(0.0)
                        hi.append(1.0)
                    elif s.knot_encoding == "sorted":
                        names.append(f"u{k}.{pname}")
                        lo.append(kt_lo)
                        hi.append(kt_hi)
                    else:
                        raise ValueError(f"unknown knot_encoding {s.knot_encoding!r}")
                else:
                    names.append(f"u{k}.{pname}")
                    lo.append(tau_lo)
                    hi.append(tau_hi)
                kinds.append(idx)
            offset += pr.n_params
        if self.free_T:
            names.append("T")
            lo.append(float(h.T_min))
            hi.append(float(h.T_max))
        self.gene_names = tuple(names)
        self.lower, self.upper = np.array(lo, dtype=float), np.array(hi, dtype=float)
        self._param_of_gene = np.array(kinds, dtype=int)

    def _value_slots(self, k: int) -> tuple[int, int]:
        """Parameter indices of motor k's torque at t = 0 and at t = T."""
        start = sum(pr.n_params for pr in self.law.profiles[:k])
        n = self.law.profiles[k].n_params
        return start, start + n - 1

    @property
    def n_var(self) -> int:
        return len(self.gene_names)

    def decode(self, Z: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Genes (B, n_var) -> parameters (B, n_params), horizons (B,)."""
        Z = np.atleast_2d(np.asarray(Z, dtype=float))
        B = Z.shape[0]
        T = Z[:, -1].copy() if self.free_T else np.full(B, self.T_fixed)
        P = np.zeros((B, self.law.n_params))
        ng = Z.shape[1] - (1 if self.free_T else 0)
        P[:, self._param_of_gene] = Z[:, :ng]
        for idx, v in self.pins.items():
            P[:, idx] = v
        if self.settings.profile == "three_piece":
            g = self.settings.min_knot_gap
            for k in range(len(self.motors)):
                i1, i2 = self._value_slots(k)[0] + 1, self._value_slots(k)[0] + 3
                a1, a2 = P[:, i1].copy(), P[:, i2].copy()
                if self.settings.knot_encoding == "fractions":
                    t1 = g + np.clip(a1, 0, 1) * (T - 3 * g)
                    t2 = t1 + g + np.clip(a2, 0, 1) * (T - 2 * g - t1)
                else:
                    t1 = np.clip(np.minimum(a1, a2), g, T - 2 * g)
                    t2 = np.clip(np.maximum(a1, a2), t1 + g, T - g)
                P[:, i1], P[:, i2] = t1, t2
        if self.settings.keep_in_bounds:
            self._keep_in_bounds(P, T)
        return P, T

    def _keep_in_bounds(self, P: np.ndarray, T: np.ndarray) -> None:
        """Shrink every motor's profile in P (B, n_params), in place, into the torque bounds on
        [0, T]: the motors' rows stacked into one call (every motor has the same profile)."""
        lo, hi = self.keep_bounds
        n, nm = self.law.profiles[0].n_params, len(self.motors)
        pinned = np.zeros(self.law.n_params, dtype=bool)
        pinned[list(self.pins)] = True
        rows = P.reshape(-1, nm, n).transpose(1, 0, 2).reshape(-1, n)  # motor-major (nm B, n)
        mask = np.repeat(pinned.reshape(nm, n), P.shape[0], axis=0)
        out = shrink_into_bounds(self.law.profiles[0], rows, np.tile(T, nm), lo, hi, mask)
        P[:] = out.reshape(nm, -1, n).transpose(1, 0, 2).reshape(P.shape)

    def encode(self, P: ArrayLike, T: ArrayLike | None = None) -> np.ndarray:
        """Parameters (B, n_params) [and horizons (B,)] -> genes (B, n_var), clipped to bounds.

        The inverse of :meth:`decode` on valid parameters (pinned values are dropped)."""
        P = np.atleast_2d(np.asarray(P, dtype=float)).copy()
        B = P.shape[0]
        T = np.full(B, self.T_fixed) if T is None else np.broadcast_to(np.asarray(T, dtype=float), (B,))
        if self.settings.profile == "three_piece" and self.settings.knot_encoding == "fractions":
            g = self.settings.min_knot_gap
            for k in range(len(self.motors)):
                i1, i2 = self._value_slots(k)[0] + 1, self._value_slots(k)[0] + 3
                t1, t2 = P[:, i1].copy(), P[:, i2].copy()
                P[:, i1] = (t1 - g) / (T - 3 * g)
                with np.errstate(divide="ignore", invalid="ignore"):  # t1 = T - 2g leaves t2 no room
                    P[:, i2] = np.nan_to_num((t2 - t1 - g) / (T - 2 * g - t1), nan=0.0)
        Z = P[:, self._param_of_gene]
        if self.free_T:
            Z = np.column_stack([Z, T])
        out: np.ndarray = np.clip(Z, self.lower, self.upper)
        return out

    def describe(self) -> dict[str, Any]:
        """JSON-able description for Result.settings."""
        s = self.settings
        return {
            "profile": s.profile,
            "n_knots": s.n_knots if s.profile == "cubic_spline" else None,
            "knot_encoding": s.knot_encoding if s.profile == "three_piece" else None,
            "min_knot_gap_s": s.min_knot_gap if s.profile == "three_piece" else None,
            "genes": list(self.gene_names),
            "lower": self.lower.tolist(),
            "upper": self.upper.tolist(),
            "pinned": {self.law.param_names[i]: v for i, v in self.pins.items()},
            "keep_in_bounds": list(self.keep_bounds) if s.keep_in_bounds else None,
            "free_T": self.free_T,
        }


def fit_genes(enc: Encoding, traj: Trajectory) -> np.ndarray:
    """Genes whose torques are nearest (least squares on the trajectory's samples, within the
    gene box) to a motion's torques: a start from any guess, e.g. collocation's free torques."""
    return fit_torques(enc, traj.t, traj.u)


def fit_torques(enc: Encoding, t: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Genes whose torques are nearest (least squares within the gene box) to the torques ``u``
    (n_motors, n) [N m] sampled at the times ``t`` (n,) [s] over [0, T = t[-1]]."""
    from scipy.optimize import least_squares

    T = float(t[-1])

    def resid(z: np.ndarray) -> np.ndarray:
        P, Tz = enc.decode(z[None, :] if not enc.free_T else np.append(z[:-1], T)[None, :])
        r: np.ndarray = (enc.law.evaluate(t, P[0], float(Tz[0])) - u).ravel()
        return r

    lo, hi = enc.lower.copy(), enc.upper.copy()
    z0 = 0.5 * (lo + hi)
    if enc.free_T:
        z0[-1] = np.clip(T, lo[-1], hi[-1])
    fit = least_squares(resid, z0, bounds=(lo, hi + 1e-12), max_nfev=200)
    z: np.ndarray = fit.x
    if enc.free_T:
        z[-1] = np.clip(T, lo[-1], hi[-1])
    return z


def reference_torque_genes(enc: Encoding, n: int = 1501) -> np.ndarray:
    """The genes fitted (:func:`fit_torques`) to the torques of the model's reference motion
    (:func:`reference_guess`'s, at the same ``n`` times), without its states."""
    g = along_path(enc.problem)
    t = np.linspace(0.0, g.T, n)
    return fit_torques(enc, t, np.asarray(g.u(t), dtype=float))

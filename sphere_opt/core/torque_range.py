"""The exact range of the GA's spline profiles over [0, T], and a shrink that keeps them in bounds.

Both profiles of :mod:`sphere_opt.core.torques` the GA searches are piecewise polynomials whose
coefficients, for fixed knot times, are linear in the knot values:

* :class:`~sphere_opt.core.torques.ThreePieceSpline`: degrees 2, 4, 2 on [0, t1], [t1, t2], [t2, T];
* :class:`~sphere_opt.core.torques.CubicSpline`: K - 1 cubics between equally spaced knots.

:func:`piece_polynomials` writes every piece as a polynomial in u in [0, 1] (the piece's own
time, scaled); its extrema lie at u = 0, 1 and at the real roots of its derivative (a cubic at
most, solved by companion-matrix eigenvalues, or by the quadratic formula, then polished by
Newton steps). So the range is exact up to rounding, on the whole interval [0, T], not on a grid:
every time the RK4 rollout (stages at k h and k h + h / 2, the last at T) or a CVODES replay
evaluates lies in it. Past T neither rollout reads the profile (the last RK4 stage is at T).

:func:`shrink_into_bounds`: the knot vector M of one motor and an *anchor* A (the same knot
times and pinned values) give the profiles f(t; A + s (M - A)) = f_A(t) + s (f_M(t) - f_A(t)).
If f_M leaves [lo, hi] and f_A does not, the largest s in [0, 1] that keeps it in bounds, s*, is
the root of a convex function of s (the largest excess over the bounds, a maximum of functions
affine in s), found by Newton steps from s = 1 (each iterate an upper bound of s*), and the
knot values become A + s (M - A) with s = (1 - EPS) times the Newton iterate, strictly inside
the bound it left. A profile already within [lo, hi] is not changed (not even by rounding), so
the map is the identity on the in-bounds family. Without pins the anchor is the constant
c = (lo + hi) / 2, and one Newton step gives s* = min((hi - c) / (max f - c), (c - lo) /
(c - min f)). With pins (mean v) the anchor's free values are v + lam (c - v), the first lam of
ANCHOR_LAMBDAS (1, 1/2, 1/4, 0) whose anchor stays within bounds: lam = 0 with one pinned value
(or equal ones) is the constant v, within bounds when v is, but a candidate can then shrink to
that constant; a motor with no anchor within bounds (a pinned value outside them, or two pins
whose anchors all overshoot) is left unshrunk.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .torques import CubicSpline, ThreePieceSpline, TorqueProfile

EPS = 1e-9  # a shrunk profile ends (1 - EPS) of the way to the bound, strictly inside it [-]
MAX_NEWTON = 50  # Newton steps on s before the anchor itself is taken (not seen in practice)
ANCHOR_LAMBDAS = (1.0, 0.5, 0.25, 0.0)  # with pins: the anchors tried, from the mid-bound to the pinned values
_LEAD_TOL = 1e-6  # a cubic derivative whose leading coefficient is below this, relative, is solved as a quadratic


def value_slots(profile: TorqueProfile) -> np.ndarray:
    """Indices of a profile's parameters that are torque values [N m] (the others are knot times)."""
    if isinstance(profile, ThreePieceSpline):
        return np.array([0, 2, 4, 5])
    if isinstance(profile, CubicSpline):
        return np.arange(profile.n_knots)
    raise ValueError(f"keep_in_bounds supports the three_piece and cubic_spline profiles, not {profile.kind!r}")


def piece_polynomials(profile: TorqueProfile, P: np.ndarray, T: np.ndarray) -> list[np.ndarray]:
    """Every piece of the profiles P (n, n_params) with horizons T (n,) as ascending polynomial
    coefficients in u in [0, 1]: a list of arrays (n, degree + 1) [N m]."""
    P, T = np.asarray(P, dtype=float), np.asarray(T, dtype=float)
    if isinstance(profile, ThreePieceSpline):
        M0, t1, M1, t2, M2 = (P[:, i] for i in range(5))
        _, c1, c2, c3, c4, b1, b2 = ThreePieceSpline.coefficients(P.T, T)
        h, h3 = t2 - t1, T - t2
        return [
            np.stack([M0, 0 * M0, M1 - M0], axis=1),
            np.stack([M1, c1 * h, c2 * h**2, c3 * h**3, c4 * h**4], axis=1),
            np.stack([M2, b1 * h3, b2 * h3**2], axis=1),
        ]
    if isinstance(profile, CubicSpline):
        y = P
        w = y @ np.asarray(profile._S).T  # moment terms m h^2 / 6 = S y, whatever the knot spacing h
        ya, yb, wa, wb = y[:, :-1], y[:, 1:], w[:, :-1], w[:, 1:]
        coef = np.stack([ya, yb - ya - 2 * wa - wb, 3 * wa, wb - wa], axis=2)  # (n, K - 1, 4)
        return [coef[:, i] for i in range(coef.shape[1])]
    raise ValueError(f"keep_in_bounds supports the three_piece and cubic_spline profiles, not {profile.kind!r}")


def _polyval(coef: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Horner: coef (n, d + 1) ascending, u (n, k) -> (n, k)."""
    if coef.shape[1] == 1:
        return np.broadcast_to(coef, u.shape)
    out: np.ndarray = coef[:, -1:] * u + coef[:, -2:-1]
    for j in range(coef.shape[1] - 3, -1, -1):
        out = out * u + coef[:, j : j + 1]
    return out


def _quadratic_roots(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Real parts of the roots of a u^2 + b u + c (n,) each, as (n, 2); NaN where undefined."""
    disc = b * b - 4 * a * c
    sq = np.sqrt(np.maximum(disc, 0.0))
    q = -0.5 * (b + np.where(b >= 0, sq, -sq))
    r1 = np.where(a != 0, q / np.where(a != 0, a, 1), -c / np.where(b != 0, b, np.nan))
    r2 = np.where(q != 0, c / np.where(q != 0, q, 1), r1)
    return np.stack([r1, r2], axis=1)


def _stationary_points(coef: np.ndarray) -> np.ndarray:
    """Candidates (n, k) in [0, 1] for the extrema of each polynomial coef (n, d + 1), d <= 4:
    u = 0, 1 and the real parts of its derivative's roots, raw and after 2 Newton steps."""
    n, d = coef.shape[0], coef.shape[1] - 1
    dc = coef[:, 1:] * np.arange(1, d + 1)  # the derivative, ascending (n, d)
    with np.errstate(all="ignore"):
        if d <= 1:
            roots = np.zeros((n, 0))
        elif d == 2:
            roots = -dc[:, :1] / dc[:, 1:2]
        elif d == 3:
            roots = _quadratic_roots(dc[:, 2], dc[:, 1], dc[:, 0])
        elif d == 4:
            scale = np.max(np.abs(dc), axis=1)
            cubic = np.abs(dc[:, 3]) > _LEAD_TOL * scale
            roots = np.zeros((n, 3))
            roots[~cubic, :2] = _quadratic_roots(dc[~cubic, 2], dc[~cubic, 1], dc[~cubic, 0])
            if np.any(cubic):
                lead = dc[cubic, 3:4]
                comp = np.zeros((int(cubic.sum()), 3, 3))
                comp[:, 1, 0] = comp[:, 2, 1] = 1.0
                comp[:, :, 2] = -dc[cubic, :3] / lead
                roots[cubic] = np.linalg.eigvals(comp).real
        else:
            raise ValueError(f"polynomial pieces of degree {d} are not supported")
    ends = np.tile([0.0, 1.0], (n, 1))
    if roots.shape[1] == 0:
        return ends
    with np.errstate(all="ignore"):
        u = np.clip(np.where(np.isnan(roots), 0.0, roots), 0.0, 1.0)
        ddc = dc[:, 1:] * np.arange(1, d)
        polished = u
        for _ in range(2):
            step = _polyval(dc, polished) / _polyval(ddc, polished)
            polished = np.clip(np.where(np.isfinite(step), polished - step, polished), 0.0, 1.0)
    return np.concatenate([ends, u, polished], axis=1)


def candidate_values(
    pieces_A: Sequence[np.ndarray], pieces_M: Sequence[np.ndarray], s: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """f_A and f_M (n, k) at the candidate extremum points of f_A + s (f_M - f_A), s (n,),
    over all pieces (lists from :func:`piece_polynomials`; pieces of one degree in one call)."""
    vA: list[np.ndarray] = []
    vM: list[np.ndarray] = []
    for deg in sorted({c.shape[1] for c in pieces_A}):
        group = [i for i, c in enumerate(pieces_A) if c.shape[1] == deg]
        cA = np.concatenate([pieces_A[i] for i in group])
        cM = np.concatenate([pieces_M[i] for i in group])
        u = _stationary_points(cA + np.tile(s, len(group))[:, None] * (cM - cA))
        n, k = s.size, u.shape[1]
        for c, out in ((cA, vA), (cM, vM)):
            out.append(_polyval(c, u).reshape(len(group), n, k).transpose(1, 0, 2).reshape(n, -1))
    return np.concatenate(vA, axis=1), np.concatenate(vM, axis=1)


def excess(v: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Largest excess over [lo, hi] of values v (n, k) [N m], (n,); <= 0 when within."""
    out: np.ndarray = np.maximum(np.max(v, axis=1) - hi, lo - np.min(v, axis=1))
    return out


def shrink_into_bounds(
    profile: TorqueProfile, P: np.ndarray, T: np.ndarray, lo: float, hi: float, pinned: np.ndarray | None = None
) -> np.ndarray:
    """Knot vectors P (n, n_params) of profiles of one kind, horizons T (n,), torque bounds [lo, hi]
    [N m] and a mask of the pinned parameters ((n_params,) or (n, n_params) bool, None: none)
    -> P with every profile within [lo, hi] on [0, T] (module docstring); rows unchanged where
    the profile already was within, or no anchor within the bounds was found."""
    P = np.array(P, dtype=float)
    T = np.asarray(T, dtype=float)
    slots = value_slots(profile)
    pinned = np.zeros(P.shape, dtype=bool) if pinned is None else np.broadcast_to(pinned, P.shape)
    pieces_M = piece_polynomials(profile, P, T)
    todo = np.flatnonzero(excess(candidate_values(pieces_M, pieces_M, np.ones(P.shape[0]))[1], lo, hi) > 0)
    if todo.size == 0:
        return P
    A, ok = _anchor(profile, P[todo], T[todo], lo, hi, pinned[todo][:, slots])
    todo, A = todo[ok], A[ok]
    pieces_A = piece_polynomials(profile, A, T[todo])
    pieces_M = [c[todo] for c in pieces_M]
    s = np.ones(todo.size)
    left = np.arange(todo.size)  # rows of todo still out of bounds at s
    vA, vM = candidate_values(pieces_A, pieces_M, s)
    for _ in range(MAX_NEWTON):
        if left.size == 0:
            break
        v = vA + s[left, None] * (vM - vA)
        over, under = v - hi, lo - v
        worst = np.argmax(np.maximum(over, under), axis=1)
        r = np.arange(left.size)
        a, m = vA[r, worst], vM[r, worst]
        bound = np.where(over[r, worst] >= under[r, worst], hi, lo)
        s[left] = np.clip((1 - EPS) * (bound - a) / (m - a), 0.0, 1.0)  # m != a where v leaves [lo, hi] and a does not
        vA, vM = candidate_values([c[left] for c in pieces_A], [c[left] for c in pieces_M], s[left])
        still = excess(vA + s[left, None] * (vM - vA), lo, hi) > 0
        left, vA, vM = left[still], vA[still], vM[still]
    s[left] = 0.0  # not converged: the anchor, within bounds
    ix = np.ix_(todo, slots)
    P[ix] = A[:, slots] + s[:, None] * (P[ix] - A[:, slots])
    return P


def _anchor(
    profile: TorqueProfile, P: np.ndarray, T: np.ndarray, lo: float, hi: float, pinned: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Anchors (n, n_params) for the rows P and whether each is within [lo, hi]: P's knot times
    and pinned values (mask (n, n_value_slots)), and in the free value slots c = (lo + hi) / 2;
    with pins (mean v_bar), the first of v_bar + lam (c - v_bar), lam in ANCHOR_LAMBDAS, that
    keeps the anchor within bounds (lam = 0 with one pinned value is the constant v)."""
    slots = value_slots(profile)
    c = 0.5 * (lo + hi)
    n_pin = pinned.sum(axis=1)
    v_bar = np.where(n_pin > 0, np.sum(np.where(pinned, P[:, slots], 0.0), axis=1) / np.maximum(n_pin, 1), c)
    A = P.copy()
    ok = n_pin == 0  # the constant c
    A[np.ix_(ok, slots)] = c
    for lam in ANCHOR_LAMBDAS:
        rows = np.flatnonzero(~ok)
        if rows.size == 0:
            break
        trial = P[rows].copy()
        trial[:, slots] = np.where(
            pinned[rows], P[np.ix_(rows, slots)], (v_bar[rows] + lam * (c - v_bar[rows]))[:, None]
        )
        pieces = piece_polynomials(profile, trial, T[rows])
        fits = excess(candidate_values(pieces, pieces, np.zeros(rows.size))[0], lo, hi) <= 0
        A[rows[fits]] = trial[fits]
        ok[rows[fits]] = True
    return A, ok

"""Torque profiles: each motor's torque as a CasADi-symbolic function of time and parameters.

A :class:`TorqueProfile` maps (t [s], p [n_params], T [s]) to a torque [N m]. ``T`` is the
horizon, symbolic so that a minimum-time search can make it a decision variable. A
:class:`ControlLaw` stacks one profile per motor and concatenates their parameters.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .errors import os_error_message
from .types import Num, Sym


class TorqueProfile:
    """Base class. Subclasses set ``param_names`` and implement :meth:`expr`."""

    kind: str = ""
    param_names: tuple[str, ...] = ()

    @property
    def n_params(self) -> int:
        return len(self.param_names)

    def expr(self, t: Sym, p: Sym, T: Sym) -> Sym:
        """Torque [N m] at time t [s] for parameters p (n_params,) and horizon T [s]."""
        raise NotImplementedError

    def breakpoints(self, p: ArrayLike, T: float) -> np.ndarray:
        """The times [s] at which the torque for parameters ``p`` and horizon ``T`` is not smooth
        (its knots; both sides of a jump), sorted; none for a smooth profile. A motion measured
        at these times as well as on a fine grid misses no kink of its torque
        (:func:`sphere_opt.dynamics.simulate.simulate_cvodes`)."""
        return np.zeros(0)

    def function(self) -> ca.Function:
        """``(t, p, T) -> (tau)`` as a named CasADi Function."""
        t, T = ca.SX.sym("t"), ca.SX.sym("T")
        p = ca.SX.sym("p", self.n_params)
        return ca.Function(f"torque_{self.kind}", [t, p, T], [self.expr(t, p, T)], ["t", "p", "T"], ["tau"])

    def __call__(self, t: ArrayLike, p: ArrayLike, T: float) -> np.ndarray:
        """Numeric evaluation on an array of times; returns shape like t."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        F = self.function().map(t.size)
        return np.asarray(F(t[None, :], np.asarray(p, dtype=float), T)).ravel()


class Constant(TorqueProfile):
    """tau(t) = value."""

    kind = "constant"
    param_names = ("value",)

    def expr(self, t: Sym, p: Sym, T: Sym) -> Sym:
        return p[0] + 0 * t


class Sine(TorqueProfile):
    """tau(t) = amplitude sin(omega t + phase) + offset; omega in rad/s, phase in rad."""

    kind = "sine"
    param_names = ("amplitude", "omega", "phase", "offset")

    def expr(self, t: Sym, p: Sym, T: Sym) -> Sym:
        return p[0] * ca.sin(p[1] * t + p[2]) + p[3]


class ThreePieceSpline(TorqueProfile):
    """The paper's spline (Fig. 11): degrees 2, 4, 2 on [0, t1], [t1, t2], [t2, T].

    Parameters [M0, t1, M1, t2, M2, Mf]: it passes through (0, M0), (t1, M1), (t2, M2), (T, Mf),
    is C2 at t1 and t2, and has zero slope at t = 0. Requires 0 < t1 < t2 < T. Past T it
    continues the last quadratic.
    """

    kind = "three_piece"
    param_names = ("M0", "t1", "M1", "t2", "M2", "Mf")

    @staticmethod
    def check_knots(t1: float, t2: float, T: float) -> None:
        """Raise ValueError unless 0 < t1 < t2 < T (the pieces would be empty or reversed, and
        the coefficients divide by t1, t2 - t1 and T - t2)."""
        if not 0 < t1 < t2 < T:
            raise ValueError(f"a three-piece spline needs 0 < t1 < t2 < T; got t1 = {t1:g}, t2 = {t2:g}, T = {T:g}")

    @staticmethod
    def coefficients(p: Num, T: Num) -> tuple[Num, Num, Num, Num, Num, Num, Num]:
        """(a, c1, c2, c3, c4, b1, b2): f1 = M0 + a t^2; f2 = M1 + sum c_k s^k, s = t - t1;
        f3 = M2 + b1 r + b2 r^2, r = t - t2."""
        M0, t1, M1, t2, M2, Mf = (p[i] for i in range(6))
        a = (M1 - M0) / t1**2
        c1, c2 = 2 * a * t1, a
        h, h3 = t2 - t1, T - t2
        # unknowns c3, c4: f2(t2) = M2 and f3(T) = Mf (with b1 = f2'(t2), b2 = f2''(t2)/2)
        A11, A12, r1 = h**3, h**4, M2 - M1 - c1 * h - c2 * h**2
        A21 = 3 * h**2 * h3 + 3 * h * h3**2
        A22 = 4 * h**3 * h3 + 6 * h**2 * h3**2
        r2 = Mf - M2 - (c1 + 2 * c2 * h) * h3 - c2 * h3**2
        det = A11 * A22 - A12 * A21
        c3 = (r1 * A22 - A12 * r2) / det
        c4 = (A11 * r2 - A21 * r1) / det
        b1 = c1 + 2 * c2 * h + 3 * c3 * h**2 + 4 * c4 * h**3
        b2 = c2 + 3 * c3 * h + 6 * c4 * h**2
        return a, c1, c2, c3, c4, b1, b2

    def breakpoints(self, p: ArrayLike, T: float) -> np.ndarray:
        """The joins t1 and t2 (C2 there: the torque's third derivative jumps)."""
        pv = np.asarray(p, dtype=float).ravel()
        return np.array(sorted((float(pv[1]), float(pv[3]))))

    def expr(self, t: Sym, p: Sym, T: Sym) -> Sym:
        M0, t1, M1, t2, M2 = (p[i] for i in range(5))
        a, c1, c2, c3, c4, b1, b2 = self.coefficients(p, T)
        s, r = t - t1, t - t2
        f1 = M0 + a * t**2
        f2 = M1 + c1 * s + c2 * s**2 + c3 * s**3 + c4 * s**4
        f3 = M2 + b1 * r + b2 * r**2
        return ca.if_else(t < t1, f1, ca.if_else(t < t2, f2, f3))


class CubicSpline(TorqueProfile):
    """Natural cubic spline through K equally spaced knots on [0, T]; parameters are the
    knot values [tau_0, ..., tau_{K-1}]. Constant past T at the last knot value."""

    kind = "cubic_spline"

    def __init__(self, n_knots: int) -> None:
        if n_knots < 2:
            raise ValueError("a cubic spline needs at least 2 knots")
        self.n_knots = n_knots
        self.param_names = tuple(f"tau_{i}" for i in range(n_knots))
        K = n_knots
        # natural spline moments m = (6/h^2) S y, with S constant for equal spacing
        S = np.zeros((K, K))
        if K > 2:
            A = np.diag(4.0 * np.ones(K - 2)) + np.diag(np.ones(K - 3), 1) + np.diag(np.ones(K - 3), -1)
            D = np.zeros((K - 2, K))
            for i in range(K - 2):
                D[i, i : i + 3] = [1.0, -2.0, 1.0]
            S[1:-1] = np.linalg.solve(A, D)
        self._S = ca.DM(S)

    def breakpoints(self, p: ArrayLike, T: float) -> np.ndarray:
        """The knots i T / (K - 1), i = 0, ..., K - 1."""
        return np.linspace(0.0, float(T), self.n_knots)

    def expr(self, t: Sym, p: Sym, T: Sym) -> Sym:
        K = self.n_knots
        h = T / (K - 1)
        m = (6 / h**2) * (self._S @ p)
        tt = ca.fmin(ca.fmax(t, 0), T)
        out: Sym = 0
        for i in range(K - 1):
            ta = i * h
            A = (ta + h - tt) / h
            B = (tt - ta) / h
            piece = A * p[i] + B * p[i + 1] + ((A**3 - A) * m[i] + (B**3 - B) * m[i + 1]) * h**2 / 6
            upper = (tt < (i + 1) * h) if i < K - 2 else 1  # the next piece's own lower edge
            out += ca.if_else(ca.logic_and(tt >= ta, upper), piece, 0)
        return out


class Samples(TorqueProfile):
    """Interpolated samples at fixed times; parameters are the sample values.

    ``hold="linear"`` interpolates linearly; ``hold="previous"`` holds each value until the next
    time (zero-order hold). Constant outside the sampled range.
    """

    kind = "samples"

    def __init__(self, times: ArrayLike, hold: str = "linear") -> None:
        self.times = np.asarray(times, dtype=float).ravel()
        if self.times.size < 2 or np.any(np.diff(self.times) <= 0):
            raise ValueError("sample times must be strictly increasing, at least two of them")
        if hold not in ("linear", "previous"):
            raise ValueError(f"hold must be 'linear' or 'previous', got {hold!r}")
        self.hold = hold
        self.param_names = tuple(f"tau_{i}" for i in range(self.times.size))

    def _grid(self) -> tuple[np.ndarray, np.ndarray]:
        """(the interpolant's grid, which sample each grid point takes): the sample times for
        ``linear``; for ``previous`` each time and a point eps = 1e-9 of the smallest step before
        the next one, where the value still is the previous sample's."""
        tk = self.times
        if self.hold == "linear":
            return tk, np.arange(tk.size)
        eps = 1e-9 * np.min(np.diff(tk))
        grid = np.empty(2 * tk.size - 1)
        grid[0::2] = tk
        grid[1::2] = tk[1:] - eps
        return grid, np.repeat(np.arange(tk.size), 2)[:-1]

    def breakpoints(self, p: ArrayLike, T: float) -> np.ndarray:
        """The interpolant's grid: the sample times, and for ``previous`` also the ends of the
        holds just before each jump."""
        return self._grid()[0]

    def expr(self, t: Sym, p: Sym, T: Sym) -> Sym:
        # A call to CasADi's linear interpolant with parametric values: O(log n) per evaluation,
        # where a chain of if_else would cost O(n). Zero-order hold interpolates linearly on a
        # grid with each value repeated just before the next time (a 1e-9-wide ramp).
        tk = self.times
        tc = ca.fmin(ca.fmax(t, tk[0]), tk[-1])
        if self.hold == "linear":
            return self._interp(tk)(tc, p)
        grid, idx = self._grid()
        return self._interp(grid)(tc, ca.vertcat(*[p[int(i)] for i in idx]))

    @staticmethod
    def _interp(grid: np.ndarray) -> ca.Function:
        return ca.interpolant("samples", "linear", [grid])

    @staticmethod
    def read_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
        """Read a two-column CSV (t, tau), header optional. Returns (times, values)."""
        rows: list[tuple[float, float]] = []
        try:
            with open(path, newline="") as fh:
                for row in csv.reader(fh):
                    if not row or row[0].strip().startswith("#"):
                        continue
                    try:
                        rows.append((float(row[0]), float(row[1])))
                    except (ValueError, IndexError):
                        if rows:
                            raise ValueError(f"{path}: bad row {row!r}") from None
        except UnicodeDecodeError:
            raise ValueError(f"{path}: not a text CSV file") from None
        except OSError as exc:
            raise ValueError(os_error_message(path, exc)) from None
        if not rows:
            raise ValueError(f"{path}: no samples")
        arr = np.array(rows)
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{path}: every sample must be a finite number")
        return arr[:, 0], arr[:, 1]


@dataclass(frozen=True)
class ControlLaw:
    """One torque profile per motor; the parameter vector is their concatenation."""

    profiles: tuple[TorqueProfile, ...]

    @property
    def n_params(self) -> int:
        return sum(pr.n_params for pr in self.profiles)

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(f"u{k}.{n}" for k, pr in enumerate(self.profiles) for n in pr.param_names)

    def split(self, p: Num) -> list[Num]:
        out, i = [], 0
        for pr in self.profiles:
            out.append(p[i : i + pr.n_params])
            i += pr.n_params
        return out

    def breakpoints(self, p: ArrayLike, T: float) -> np.ndarray:
        """Every profile's :meth:`TorqueProfile.breakpoints` within [0, T] [s], sorted, once each."""
        parts = [pr.breakpoints(pk, T) for pr, pk in zip(self.profiles, self.split(np.asarray(p, dtype=float).ravel()))]
        b = np.unique(np.concatenate([np.zeros(0), *parts]))
        out: np.ndarray = b[(b >= 0) & (b <= T)]
        return out

    def expr(self, t: Sym, p: Sym, T: Sym) -> Sym:
        """Torques (n_motors,) at time t."""
        return ca.vertcat(*[pr.expr(t, pk, T) for pr, pk in zip(self.profiles, self.split(p))])

    def function(self) -> ca.Function:
        """``(t, p, T) -> (tau[n_motors])``."""
        t, T = ca.SX.sym("t"), ca.SX.sym("T")
        p = ca.SX.sym("p", self.n_params)
        return ca.Function("control_law", [t, p, T], [self.expr(t, p, T)], ["t", "p", "T"], ["tau"])

    def evaluate(self, t: ArrayLike, p: ArrayLike, T: float) -> np.ndarray:
        """Torques on a time grid: shape (n_motors, len(t))."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        F = self.function().map(t.size)
        return np.asarray(F(t[None, :], np.asarray(p, dtype=float), T))

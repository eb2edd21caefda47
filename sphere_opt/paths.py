"""Desired ground paths: a straight line, a circle, a polyline.

Each path gives, for ground points (x, y) of shape (..., n), the distance to the path, and a
time-parametrised reference point moving along it over [0, T]. The circle also measures the
polar angle swept about its centre as a sum of small increments, so it never jumps.
Everything is written with NumPy-or-CasADi operations so the same code serves metrics
(NumPy arrays) and transcriptions (CasADi expressions).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


def _ops(a):
    return ca if isinstance(a, (ca.SX, ca.MX, ca.DM)) else np


@dataclass(frozen=True)
class Circle:
    """Circle of ``radius`` [m] about ``center`` [m]; ``direction`` +1 counter-clockwise, -1
    clockwise. The reference point starts at polar angle ``start_angle`` [rad] and sweeps
    ``laps`` turns at a uniform rate over [0, T]."""

    center: tuple[float, float]
    radius: float
    direction: int = 1
    start_angle: float = 0.0
    laps: float = 1.0

    def distance(self, x, y):
        """Radial error | |p - c| - r | [m]."""
        m = _ops(x)
        dx, dy = x - self.center[0], y - self.center[1]
        return m.fabs(m.sqrt(dx**2 + dy**2) - self.radius) if m is ca else np.abs(np.hypot(dx, dy) - self.radius)

    def signed_radial(self, x, y):
        """|p - c| - r [m] (positive outside)."""
        m = _ops(x)
        return m.sqrt((x - self.center[0]) ** 2 + (y - self.center[1]) ** 2) - self.radius

    def reference(self, t, T):
        """Reference point (xr, yr) at times t for horizon T."""
        m = _ops(t)
        ang = self.start_angle + self.direction * 2 * np.pi * self.laps * t / T
        return self.center[0] + self.radius * m.cos(ang), self.center[1] + self.radius * m.sin(ang)

    def swept_angle(self, x, y):
        """Polar angle swept about the centre [rad], signed by ``direction`` (positive when the
        robot goes the intended way), as the sum of atan2 increments between samples."""
        rx, ry = x - self.center[0], y - self.center[1]
        if isinstance(x, np.ndarray):
            cr = rx[..., :-1] * ry[..., 1:] - ry[..., :-1] * rx[..., 1:]
            dt = rx[..., :-1] * rx[..., 1:] + ry[..., :-1] * ry[..., 1:]
            return self.direction * np.sum(np.arctan2(cr, dt), axis=-1)
        n = x.numel()
        total = 0
        for k in range(n - 1):
            cr = rx[k] * ry[k + 1] - ry[k] * rx[k + 1]
            dt = rx[k] * rx[k + 1] + ry[k] * ry[k + 1]
            total += ca.atan2(cr, dt)
        return self.direction * total

    @property
    def scale(self) -> float:
        """Length used for percentages [m]."""
        return self.radius


@dataclass(frozen=True)
class Polyline:
    """A polyline through ``points`` [(x, y), ...]; a straight line is a two-point polyline.
    The reference point moves at uniform speed along it over [0, T]."""

    points: tuple[tuple[float, float], ...]

    def _segments(self):
        P = np.asarray(self.points, dtype=float)
        return P[:-1], P[1:]

    def distance(self, x, y):
        """Distance to the nearest segment [m]."""
        A, B = self._segments()
        m = _ops(x)
        best = None
        for a, b in zip(A, B):
            d = b - a
            L2 = float(d @ d)
            s = ((x - a[0]) * d[0] + (y - a[1]) * d[1]) / L2
            s = m.fmin(m.fmax(s, 0), 1) if m is ca else np.clip(s, 0, 1)
            e = m.sqrt((x - a[0] - s * d[0]) ** 2 + (y - a[1] - s * d[1]) ** 2)
            best = e if best is None else (m.fmin(best, e) if m is ca else np.minimum(best, e))
        return best

    def reference(self, t, T):
        A, B = self._segments()
        L = np.linalg.norm(B - A, axis=1)
        cum = np.concatenate([[0], np.cumsum(L)])
        if isinstance(t, np.ndarray):
            s = np.clip(t / T, 0, 1) * cum[-1]
            return np.interp(s, cum, np.asarray(self.points)[:, 0]), np.interp(s, cum, np.asarray(self.points)[:, 1])
        s = ca.fmin(ca.fmax(t / T, 0), 1) * cum[-1]
        xr, yr = A[0][0], A[0][1]
        for k in range(len(L)):
            frac = ca.fmin(ca.fmax((s - cum[k]) / L[k], 0), 1)
            xr, yr = xr + frac * (B[k][0] - A[k][0]), yr + frac * (B[k][1] - A[k][1])
        return xr, yr

    def swept_angle(self, x, y):
        return None

    @property
    def scale(self) -> float:
        A, B = self._segments()
        return float(np.sum(np.linalg.norm(B - A, axis=1)))


Path = Circle | Polyline

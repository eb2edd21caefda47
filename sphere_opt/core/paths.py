"""Desired ground paths: a circle, a polyline (a straight line is a two-point one), a
figure-eight (lemniscate of Bernoulli), a smooth spline through waypoints, and a path read from
samples in a CSV file.

Each path gives, for ground points (x, y) of shape (..., n), the distance to the path, and a
time-parametrised reference point moving along it over [0, T] with its unit tangent. The circle
also measures the polar angle swept about its centre as a sum of small increments, so it never
jumps. Everything is written with NumPy-or-CasADi operations so the same code serves metrics
(NumPy arrays) and transcriptions (CasADi expressions).

The figure-eight and the spline are represented by dense samples at uniform arc length, i.e. by
a :class:`Polyline`: distance, reference and tangent are then the polyline's, within the
sampling error of a chord (the sagitta h^2 kappa / 8, well under a millimetre at the default
sample counts for curvature radii of a metre or more).
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from functools import cached_property
from types import ModuleType

import casadi as ca
import numpy as np

from .types import Num


def _ops(a: Num) -> ModuleType:
    return ca if isinstance(a, (ca.SX, ca.MX, ca.DM)) else np


def safe_sqrt(q: Num) -> Num:
    """sqrt(q) of a sum of squares q >= 0, whose derivative is 0 instead of NaN at q = 0 (at rest,
    on a path, at a circle's centre): CasADi's sqrt has an infinite slope there, and 0 x inf is
    NaN in any product of derivatives. The value is sqrt's, bit for bit."""
    if isinstance(q, (ca.SX, ca.MX)):
        positive: Num = q > 0  # Num (Any): CasADi's stubs type if_else per class, not for SX | MX
        root: Num = ca.sqrt(q)
        return ca.if_else(positive, root, 0)
    return np.sqrt(q)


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

    def distance(self, x: Num, y: Num) -> Num:
        """Radial error | |p - c| - r | [m]."""
        m = _ops(x)
        dx, dy = x - self.center[0], y - self.center[1]
        return m.fabs(safe_sqrt(dx**2 + dy**2) - self.radius) if m is ca else np.abs(np.hypot(dx, dy) - self.radius)

    def signed_radial(self, x: Num, y: Num) -> Num:
        """|p - c| - r [m] (positive outside)."""
        return safe_sqrt((x - self.center[0]) ** 2 + (y - self.center[1]) ** 2) - self.radius

    def _angle(self, t: Num, T: Num) -> Num:
        return self.start_angle + self.direction * 2 * np.pi * self.laps * t / T

    def reference(self, t: Num, T: Num) -> tuple[Num, Num]:
        """Reference point (xr, yr) [m] at times t [s] for horizon T [s]."""
        m, ang = _ops(t), self._angle(t, T)
        return self.center[0] + self.radius * m.cos(ang), self.center[1] + self.radius * m.sin(ang)

    def tangent(self, t: Num, T: Num) -> tuple[Num, Num]:
        """Unit tangent (tx, ty) of the reference's motion at times t."""
        m, ang = _ops(t), self._angle(t, T)
        return -self.direction * m.sin(ang), self.direction * m.cos(ang)

    def swept_angle(self, x: Num, y: Num) -> Num:
        """Polar angle swept about the centre [rad], signed by ``direction`` (positive when the
        robot goes the intended way), as the sum of atan2 increments between samples."""
        rx, ry = x - self.center[0], y - self.center[1]
        if isinstance(x, np.ndarray):
            cr = rx[..., :-1] * ry[..., 1:] - ry[..., :-1] * rx[..., 1:]
            dt = rx[..., :-1] * rx[..., 1:] + ry[..., :-1] * ry[..., 1:]
            return self.direction * np.sum(np.arctan2(cr, dt), axis=-1)
        n = x.numel()
        total: Num = 0
        for k in range(n - 1):
            cr = rx[k] * ry[k + 1] - ry[k] * rx[k + 1]
            dt = rx[k] * rx[k + 1] + ry[k] * ry[k + 1]
            total += ca.atan2(cr, dt)
        return self.direction * total

    @property
    def scale(self) -> float:
        """Length used for percentages [m]."""
        return self.radius


def _segment_distance_np(x: Num, y: Num, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Distance [m] from points (x, y) of any shape to the nearest of the segments A[k] -> B[k]
    (each (S, 2)); vectorised over segments in chunks of points."""
    x = np.asarray(x, dtype=float)
    px, py = x.ravel(), np.broadcast_to(np.asarray(y, dtype=float), x.shape).ravel()
    D = B - A
    L2 = np.maximum(np.sum(D**2, axis=1), 1e-300)
    out = np.empty(px.size)
    step = max(1, 1_000_000 // len(A))
    for i in range(0, px.size, step):
        qx, qy = px[i : i + step, None] - A[:, 0], py[i : i + step, None] - A[:, 1]
        s = np.clip((qx * D[:, 0] + qy * D[:, 1]) / L2, 0.0, 1.0)
        out[i : i + step] = np.sqrt(np.min((qx - s * D[:, 0]) ** 2 + (qy - s * D[:, 1]) ** 2, axis=1))
    return out.reshape(x.shape)


@dataclass(frozen=True)
class Polyline:
    """A polyline through ``points`` [(x, y), ...] [m]; a straight line is a two-point polyline.
    The reference point moves at uniform speed along it over [0, T]; on a closed polyline (last
    point equal to the first) it goes round ``laps`` times."""

    points: tuple[tuple[float, float], ...]
    laps: float = 1.0

    def __post_init__(self) -> None:
        if len(self.points) < 2:
            raise ValueError("a polyline needs at least two points")
        if self.laps != 1.0 and not self.closed:
            raise ValueError("laps other than 1 need a closed path (last point equal to the first)")

    @cached_property
    def _P(self) -> np.ndarray:
        return np.asarray(self.points, dtype=float)

    @cached_property
    def _cum(self) -> np.ndarray:
        """Arc length at each point [m], shape (n,)."""
        return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(self._P, axis=0), axis=1))])

    @cached_property
    def _tangents(self) -> np.ndarray:
        """Unit tangents at the points (n, 2): central differences, one-sided at open ends."""
        P = self._P
        if self.closed:
            d = np.roll(P[:-1], -1, axis=0) - np.roll(P[:-1], 1, axis=0)
            d = np.vstack([d, d[:1]])
        else:
            d = np.gradient(P, axis=0)
        out: np.ndarray = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
        return out

    @property
    def closed(self) -> bool:
        return len(self.points) > 2 and np.allclose(self.points[0], self.points[-1])

    def distance(self, x: Num, y: Num) -> Num:
        """Distance to the nearest segment [m]."""
        if not isinstance(x, (ca.SX, ca.MX, ca.DM)):
            return _segment_distance_np(x, y, self._P[:-1], self._P[1:])
        return safe_sqrt(self.squared_distance(x, y))

    def squared_distance(self, x: Num, y: Num) -> Num:
        """The squared distance to the nearest segment [m^2], with no square root: the NLP's
        e^2 rows and integrands, whose derivatives of sqrt(q)^2 would cancel terms of order 1/q
        on the path (q -> 0) and leave IPOPT a Hessian of rounding noise there."""
        A, B = self._P[:-1], self._P[1:]
        if not isinstance(x, (ca.SX, ca.MX, ca.DM)):
            return _segment_distance_np(x, y, A, B) ** 2
        best: Num = None
        for a, b in zip(A, B):
            d = b - a
            s = ca.fmin(ca.fmax(((x - a[0]) * d[0] + (y - a[1]) * d[1]) / max(float(d @ d), 1e-300), 0), 1)
            q = (x - a[0] - s * d[0]) ** 2 + (y - a[1] - s * d[1]) ** 2
            best = q if best is None else ca.fmin(best, q)
        return best

    def _arc(self, t: Num, T: Num) -> Num:
        """Arc length [m] of the reference point at times t."""
        m, L = _ops(t), float(self._cum[-1])
        s = m.fmin(m.fmax(t / T, 0), 1) * self.laps * L
        if self.laps == 1.0:
            return s
        return s - L * m.floor(s / L)  # closed: once round is the arc length modulo L

    def _interp(self, s: Num, values: np.ndarray) -> Num:
        if isinstance(s, (ca.SX, ca.MX, ca.DM)):
            return ca.pw_lin(s, ca.DM(self._cum), ca.DM(values))  # type: ignore[arg-type]  # stubs: no MX
        return np.interp(s, self._cum, values)

    def reference(self, t: Num, T: Num) -> tuple[Num, Num]:
        """Reference point (xr, yr) [m] at times t [s], moving at uniform speed, for horizon T."""
        s = self._arc(t, T)
        return self._interp(s, self._P[:, 0]), self._interp(s, self._P[:, 1])

    def tangent(self, t: Num, T: Num) -> tuple[Num, Num]:
        """Unit tangent (tx, ty) at the reference point (the points' tangents, interpolated)."""
        s = self._arc(t, T)
        tx, ty = self._interp(s, self._tangents[:, 0]), self._interp(s, self._tangents[:, 1])
        n = _ops(tx).sqrt(tx**2 + ty**2)
        return tx / n, ty / n

    def swept_angle(self, x: Num, y: Num) -> None:
        return None

    @property
    def scale(self) -> float:
        """Length used for percentages: the polyline's length [m]."""
        return float(self._cum[-1])


def resample(curve: np.ndarray, n: int) -> tuple[tuple[float, float], ...]:
    """``n`` points at uniform arc length along a densely sampled curve (m, 2)."""
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))])
    s = np.linspace(0.0, cum[-1], n)
    return tuple(zip(np.interp(s, cum, curve[:, 0]).tolist(), np.interp(s, cum, curve[:, 1]).tolist()))


class Sampled:
    """A smooth curve represented by its ``polyline`` of samples at uniform arc length: the
    distance, reference point and tangent are the polyline's. No polar angle is swept (a
    figure-eight sweeps none about its crossing; an open curve has no centre)."""

    @property
    def polyline(self) -> Polyline:
        raise NotImplementedError

    def distance(self, x: Num, y: Num) -> Num:
        """Distance to the curve [m]."""
        return self.polyline.distance(x, y)

    def squared_distance(self, x: Num, y: Num) -> Num:
        """Squared distance to the curve [m^2] (:meth:`Polyline.squared_distance`)."""
        return self.polyline.squared_distance(x, y)

    def reference(self, t: Num, T: Num) -> tuple[Num, Num]:
        """Reference point (xr, yr) [m] at times t [s], moving at uniform speed, for horizon T."""
        return self.polyline.reference(t, T)

    def tangent(self, t: Num, T: Num) -> tuple[Num, Num]:
        """Unit tangent (tx, ty) at the reference point."""
        return self.polyline.tangent(t, T)

    def swept_angle(self, x: Num, y: Num) -> None:
        return None


@dataclass(frozen=True)
class Lemniscate(Sampled):
    """Figure-eight: the lemniscate of Bernoulli, x = a sin s / (1 + cos^2 s),
    y = -d a sin s cos s / (1 + cos^2 s) for s in [0, 2 pi), rotated by ``rotation`` [rad] and
    moved to ``center`` [m] (its crossing point). It spans 2a along its axis and a / sqrt(2)
    across, is 5.244 a long, and its tightest turns, at the lobe tips, have a curvature radius
    of a / 3 (Gerono's lemniscate, of the same length, turns twice as tightly: 0.21 a over
    6.10 a, which is why Bernoulli's is the one here). The first lobe (s in [0, pi]) is travelled
    counter-clockwise for ``direction`` d = +1, clockwise for -1; the reference point starts at
    the crossing and goes round ``laps`` times at uniform speed. Represented by ``samples``
    points at uniform arc length (:class:`Polyline`)."""

    center: tuple[float, float]
    a: float
    direction: int = 1
    rotation: float = 0.0
    laps: float = 1.0
    samples: int = 241

    @cached_property
    def polyline(self) -> Polyline:
        s = np.linspace(0.0, 2 * np.pi, 20 * self.samples)
        den = 1.0 + np.cos(s) ** 2
        u, v = self.a * np.sin(s) / den, -self.direction * self.a * np.sin(s) * np.cos(s) / den
        c, sn = np.cos(self.rotation), np.sin(self.rotation)
        curve = np.column_stack([self.center[0] + c * u - sn * v, self.center[1] + sn * u + c * v])
        pts = resample(curve, self.samples)
        return Polyline(pts[:-1] + pts[:1], self.laps)  # closed exactly

    @property
    def scale(self) -> float:
        """Length used for percentages: the half-width a [m] (the circle's radius analogue)."""
        return self.a


@dataclass(frozen=True)
class Spline(Sampled):
    """A smooth curve through ``waypoints`` [(x, y), ...] [m] (at least 4): CasADi's cubic
    B-spline interpolant of x and y against the chord length, i.e. C2 and through every waypoint.
    The reference point moves at uniform speed. Represented by ``samples`` points at uniform arc
    length (:class:`Polyline`)."""

    waypoints: tuple[tuple[float, float], ...]
    samples: int = 241

    def __post_init__(self) -> None:
        if len(self.waypoints) < 4:
            raise ValueError(f"a spline needs at least 4 waypoints, got {len(self.waypoints)}")
        if np.any(np.linalg.norm(np.diff(np.asarray(self.waypoints, dtype=float), axis=0), axis=1) <= 0):
            raise ValueError("spline waypoints must be distinct from their neighbours")

    @cached_property
    def polyline(self) -> Polyline:
        W = np.asarray(self.waypoints, dtype=float)
        u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
        fine = np.linspace(0.0, u[-1], 20 * self.samples)
        xs = ca.interpolant("x", "bspline", [u.tolist()], W[:, 0].tolist())
        ys = ca.interpolant("y", "bspline", [u.tolist()], W[:, 1].tolist())
        curve = np.column_stack([np.asarray(xs(fine)).ravel(), np.asarray(ys(fine)).ravel()])
        return Polyline(resample(curve, self.samples))

    @property
    def scale(self) -> float:
        """Length used for percentages: the curve's length [m]."""
        return self.polyline.scale


def read_points_csv(path: str | os.PathLike[str]) -> tuple[tuple[float, float], ...]:
    """Points (x, y) [m] from a CSV file with a header naming columns ``x`` and ``y`` (other
    columns are ignored). Raises ValueError with a one-line message on a bad file."""
    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    if not rows or not {"x", "y"} <= set(rows[0]):
        raise ValueError(f"{path}: needs a header with columns x and y")
    try:
        pts = tuple((float(r["x"]), float(r["y"])) for r in rows)
    except (TypeError, ValueError):
        raise ValueError(f"{path}: every row needs numbers in x and y") from None
    if len(pts) < 2 or not np.all(np.isfinite(pts)):
        raise ValueError(f"{path}: needs at least two finite points")
    return pts


Path = Circle | Polyline | Lemniscate | Spline

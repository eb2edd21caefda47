"""A sampled motion, :class:`Trajectory`, and its dense output (:func:`interpolate`)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from ..models.base import Model


@dataclass
class Trajectory:
    """A sampled motion.

    Attributes:
        model: the model that produced it.
        t: times [s], shape (n,).
        x: states, shape (nx, n), in ``model.state_names`` order.
        u: torques [N m], shape (nu, n).
        work: cumulative motor work int(sum of powers) dt [J], shape (n,), integrated with the
            motion (a quadrature in CVODES, an extra state in RK4).
        dense: the same motion sampled densely (a Trajectory on a fine grid that holds ``t``,
            the torque law's breakpoints and a step of at most 1 ms), or None: what the metrics
            are measured on (:attr:`measured`), so that a peak between the samples ``t`` is not
            missed. A CVODES simulation keeps one (:func:`sphere_opt.dynamics.simulate.simulate_cvodes`);
            a plan (collocation's points, an RK4 grid) has none: its samples are the motion.
    """

    model: Model
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    work: np.ndarray
    dense: Trajectory | None = None

    @property
    def measured(self) -> Trajectory:
        """The samples the metrics are measured on: :attr:`dense` when there is one, else itself."""
        return self if self.dense is None else self.dense

    @cached_property
    def report(self) -> dict[str, np.ndarray]:
        """The model's report outputs (x, y, angles, torques, powers, energy, ...), each (n,)."""
        rep = self.model.evaluate_report(self.x, self.u)
        for k in self.model.unwrap:  # Euler angles wrap; unwrap for readable plots and CSVs
            rep[k] = np.unwrap(rep[k])
        return {"t": self.t, **rep}

    def energy_work_residual(self) -> float:
        """max over t of |E(t) - E(0) - W(t)| [J], on the :attr:`measured` samples: zero for exact
        dynamics."""
        m = self.measured
        E = m.report["energy"]
        return float(np.max(np.abs(E - E[0] - m.work)))

    @property
    def finite(self) -> bool:
        return bool(np.all(np.isfinite(self.x)))


def _hermite(t: np.ndarray, y: np.ndarray, dy: np.ndarray, tq: np.ndarray) -> np.ndarray:
    """Cubic Hermite interpolation of rows y (k, n) with slopes dy at sorted t (n,), at tq (m,)."""
    i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, t.size - 2)
    h = t[i + 1] - t[i]
    s = (tq - t[i]) / h
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    out: np.ndarray = h00 * y[:, i] + h10 * h * dy[:, i] + h01 * y[:, i + 1] + h11 * h * dy[:, i + 1]
    return out


def interpolate(traj: Trajectory, t: ArrayLike) -> Trajectory:
    """``traj`` at times ``t`` [s] (scalar or array, within [t0, T]).

    States and work: cubic Hermite between samples, with the slopes the model gives at each
    sample (``model.ode`` and the summed motor power), so the error is O(h^4) where the
    motion is smooth. Torques: linear between samples. Repeated sample times (a collocation
    mesh point that is also a collocation point) keep their first sample."""
    tq = np.atleast_1d(np.asarray(t, dtype=float))
    ts, keep = np.unique(traj.t, return_index=True)
    if tq.size and (tq.min() < ts[0] - 1e-12 or tq.max() > ts[-1] + 1e-12):
        raise ValueError(f"t: the motion is sampled on [{ts[0]:g}, {ts[-1]:g}] s; got {tq.min():g} to {tq.max():g}")
    tq = np.clip(tq, ts[0], ts[-1])
    x, u, w = traj.x[:, keep], traj.u[:, keep], traj.work[keep]
    if ts.size < 2:
        return Trajectory(
            traj.model, tq, np.repeat(x, tq.size, axis=1), np.repeat(u, tq.size, axis=1), np.repeat(w, tq.size)
        )
    m = traj.model
    xdot = np.asarray(m.ode.map(ts.size)(x, u))
    power = np.asarray(m.power.map(ts.size)(x, u)).sum(axis=0)
    xq = _hermite(ts, x, xdot, tq)
    wq = _hermite(ts, w[None, :], power[None, :], tq)[0]
    uq = np.vstack([np.interp(tq, ts, row) for row in u])
    return Trajectory(m, tq, xq, uq, wq)

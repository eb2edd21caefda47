"""The time grid of a collocation transcription and the order of its points.

States live at N + 1 mesh points and N d collocation points; they are stored as the columns
of one matrix, ``[mesh_0 .. mesh_N, coll_(0,1) .. coll_(0,d), coll_(1,1) .. coll_(N-1,d)]``.
Times are normalised to [0, 1] (multiply by T).

* **Trajectory points**: the mesh points and the collocation points strictly inside an interval,
  in time order (Radau's tau = 1 point is the next mesh point and is left out). They make the
  output trajectory and the sweep sum.
* **Constraint points**: the trajectory points, plus, when the torque is piecewise constant, the
  left limit of the torque at each inner mesh point (the mesh state with the previous interval's
  torque), so that path constraints hold on both sides of every torque jump.

* **Check points** (``extra`` per interval): equally spaced points strictly between an
  interval's collocation points where the state is the collocation polynomial, so that a peak
  (power, path error) cannot bulge unseen between the constraint points. The constraint points
  and the check points together are the *path points*; :attr:`Layout.selection` maps the state
  columns onto them linearly.

A point's torque comes from interval ``ctrl`` (piecewise constant controls) or from the state
itself (torque carried as a state, ``continuous=True``).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .scheme import Scheme


@dataclass(frozen=True)
class Layout:
    """Grid of N uniform intervals with the collocation points of ``scheme``."""

    N: int
    scheme: Scheme
    continuous: bool  # torque carried as a state (continuous, piecewise linear)
    extra: int = 0  # check points per interval

    @property
    def d(self) -> int:
        return self.scheme.degree

    @property
    def n_cols(self) -> int:
        return self.N + 1 + self.N * self.d

    @cached_property
    def t_mesh(self) -> np.ndarray:
        return np.linspace(0.0, 1.0, self.N + 1)

    @cached_property
    def t_coll(self) -> np.ndarray:
        """(N d,) normalised times of the collocation points, interval-major."""
        k = np.repeat(np.arange(self.N), self.d)
        return (k + np.tile(self.scheme.tau, self.N)) / self.N

    @cached_property
    def t_cols(self) -> np.ndarray:
        return np.concatenate([self.t_mesh, self.t_coll])

    def coll_col(self, k: int, j: int) -> int:
        """Column of collocation point j (0-based) of interval k."""
        return self.N + 1 + k * self.d + j

    @cached_property
    def _traj(self) -> tuple[np.ndarray, np.ndarray]:
        inner = [j for j in range(self.d) if self.scheme.tau[j] < 1 - 1e-12]
        cols, ctrl = [], []
        for k in range(self.N):
            cols.append(k)
            ctrl.append(k)
            for j in inner:
                cols.append(self.coll_col(k, j))
                ctrl.append(k)
        cols.append(self.N)
        ctrl.append(self.N - 1)
        return np.array(cols), np.array(ctrl)

    @property
    def traj_cols(self) -> np.ndarray:
        return self._traj[0]

    @property
    def traj_ctrl(self) -> np.ndarray:
        return self._traj[1]

    @property
    def traj_t(self) -> np.ndarray:
        return self.t_cols[self.traj_cols]

    @cached_property
    def _con(self) -> tuple[np.ndarray, np.ndarray]:
        cols, ctrl = list(self.traj_cols), list(self.traj_ctrl)
        if not self.continuous:
            for k in range(self.N - 1):  # left limit at the inner mesh point k + 1
                cols.append(k + 1)
                ctrl.append(k)
        return np.array(cols), np.array(ctrl)

    @property
    def con_cols(self) -> np.ndarray:
        return self._con[0]

    @property
    def con_ctrl(self) -> np.ndarray:
        return self._con[1]

    @property
    def con_t(self) -> np.ndarray:
        return self.t_cols[self.con_cols]

    @property
    def coll_ctrl(self) -> np.ndarray:
        """Interval of each collocation point, (N d,)."""
        return np.repeat(np.arange(self.N), self.d)

    @cached_property
    def _extra(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(tau, ctrl, weights) of the check points: normalised times, interval, and the Lagrange
        weights (n_extra, d+1) of the interval's nodes [0, tau_1..tau_d]."""
        if self.extra == 0:
            return np.zeros(0), np.zeros(0, dtype=int), np.zeros((0, self.d + 1))
        nodes = np.concatenate([[0.0], self.scheme.tau])
        taus = np.linspace(0, 1, self.extra + 2)[1:-1]
        L = np.ones((taus.size, nodes.size))
        for r in range(nodes.size):
            for q in range(nodes.size):
                if q != r:
                    L[:, r] *= (taus - nodes[q]) / (nodes[r] - nodes[q])
        k = np.repeat(np.arange(self.N), taus.size)
        return (k + np.tile(taus, self.N)) / self.N, k, np.tile(L, (self.N, 1))

    @property
    def point_t(self) -> np.ndarray:
        """Normalised times of the path points (constraint points, then check points)."""
        return np.concatenate([self.con_t, self._extra[0]])

    @property
    def point_ctrl(self) -> np.ndarray:
        return np.concatenate([self.con_ctrl, self._extra[1]]).astype(int)

    @cached_property
    def selection(self) -> np.ndarray:
        """(n_cols, n_points): state columns -> path points (X_points = X_cols @ selection)."""
        nc, ne = self.con_cols.size, self._extra[0].size
        S = np.zeros((self.n_cols, nc + ne))
        S[self.con_cols, np.arange(nc)] = 1.0
        _, k, L = self._extra
        for i in range(ne):
            cols = [int(k[i])] + [self.coll_col(int(k[i]), j) for j in range(self.d)]
            S[cols, nc + i] = L[i]
        return S

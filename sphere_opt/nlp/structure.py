"""The structure of a collocation NLP: one immutable value holding everything that decides its
shape and nothing numeric, and what follows from it: the scheme's coefficients, the time grid
and its points, the order of the variables.

Two problems with equal :class:`Structure` share one built NLP (see ``solvers.collocation``);
their numbers (horizon, bounds, caps, boundary values, tolerance, join time, weights, initial
state, scales) enter only as variable bounds, constraint bounds and parameters.

**Scheme.** On one interval of length h the state is the polynomial of degree d through the
interval's start X_0 and its d collocation points X_1..X_d at normalised times tau_1..tau_d in
(0, 1]: ``xdot_j = (1/h) sum_r C[r, j] X_r``, ``X_end = sum_r D[r] X_r``,
``int_0^h f dt ~ h sum_j B[j] f(X_j)``. Legendre points are the Gauss points (order 2d, none
at the ends); Radau points the Gauss-Radau points (order 2d - 1, the last at tau = 1).

**Grid.** States live at N + 1 mesh points and N d collocation points, stored as the columns
``[mesh_0 .. mesh_N, coll_(0,1) .. coll_(0,d), coll_(1,1) .. coll_(N-1,d)]``; times are
normalised to [0, 1] (multiply by T).

* *Trajectory points*: the mesh points and the collocation points strictly inside an interval,
  in time order (Radau's tau = 1 point is the next mesh point). The output trajectory, the sweep.
* *Constraint points*: the trajectory points, plus, when the torque is piecewise constant, the
  left limit of the torque at each inner mesh point, so that path constraints hold on both sides
  of every torque jump.
* *Check points* (``extra_points`` per interval): equally spaced points strictly between an
  interval's collocation points, on the collocation polynomial, so that a peak cannot bulge
  unseen. Constraint and check points together are the *path points*; :attr:`Structure.selection`
  maps the state columns onto them linearly.

A point's torque comes from interval ``ctrl`` (piecewise constant controls) or from the state
itself (``continuous``: the torque is a state, its rate the control, under a slew limit).

**Variables** (all scaled, ``x = s * z``), in this order: Zk (nz, N+1) at the mesh points, Zc
(nz, N d) at the collocation points, W (nw, N), T (1, N) when free, ``e_<term>`` (1, N) per
peak objective term and ``s_<term>`` (n, N d) per abs-integral term, and, when :attr:`Structure.staged`
with a sweep, ``sweep`` (1, N+1), the angle swept up to each mesh point; each part column-major.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..core import objectives
from ..core.constraints import Constraint, effective_angles, path_constraints, problem_constraints, sweeps
from ..core.objectives import PointQuantities
from ..core.problem import Objective, Problem
from .point_functions import depends_on_control, signed_error

SCHEMES = ("legendre", "radau")


@dataclass(frozen=True)
class Structure:
    """What decides a collocation NLP's shape (the module docstring); hashable, the cache key.
    The properties (grid, coefficients, variable order) are derived, not compared."""

    model: str
    params: tuple[tuple[str, float], ...]
    nx: int  # the model's states
    nu: int  # and torques
    scheme: str  # "legendre" or "radau"
    degree: int
    N: int
    dynamics: str  # "implicit" or "explicit"
    extra_points: int  # check points per interval
    build: str  # how the derivatives are made (``nlp.collocation.BUILDS``)
    free_T: bool
    continuous: bool  # torque carried as a state, its rate the control (slew limit)
    angle_names: tuple[str, ...]
    path_constraints: tuple[Constraint, ...]  # their shapes (no numbers), in row order
    bc0: tuple[str, ...]  # initial conditions that depend on the torque (constraint rows)
    bcT: tuple[str, ...]
    path: object | None  # the Path object (geometry is structural)
    path_error: str | None
    signed_error: bool  # the path error has a signed form: |e| <= c is -c <= e <= c (``point_functions``)
    sweep: bool
    terms: tuple[str, ...]  # active objective terms, in registry order (``sphere_opt.core.objectives``)
    objective: Objective  # the terms' options (weights zeroed: they are parameters)
    slack_rows: tuple[int, ...]  # rows at a point of each abs-integral term (:attr:`slack_terms`)
    ipopt: tuple[tuple[str, object], ...]
    # every row reads only its own interval's variables (a stage of ``nlp.stages``, as fatrop needs):
    # a point at an interval's end (the left limit at the next mesh point, the final point, the
    # terminal conditions) is read off the interval's polynomial, sum_r D[r] X_r, not the next mesh
    # state (equal at a solution, by continuity)
    staged: bool = False
    attitude: tuple[float, ...] = ()  # the terminal attitude's target quaternion (its rows are made from it), or ()

    # --- sizes and objective terms ---------------------------------------------------------
    @property
    def d(self) -> int:
        return self.degree

    @property
    def nz(self) -> int:
        """States per column: the model's, and the torques when they are states."""
        return self.nx + (self.nu if self.continuous else 0)

    @property
    def nw(self) -> int:
        return self.nu

    @cached_property
    def peak_terms(self) -> tuple:
        """The active objective terms written as an epigraph variable (``peak`` form)."""
        return tuple(t for t in map(objectives.get, self.terms) if t.form(self.objective) == "peak")

    @cached_property
    def slack_terms(self) -> tuple:
        """The active objective terms written with slack variables (``abs_integral`` form)."""
        return tuple(t for t in map(objectives.get, self.terms) if t.form(self.objective) == "abs_integral")

    @staticmethod
    def peak_part(t) -> str:
        """The variable part of peak term ``t``'s epigraph variable."""
        return f"e_{t.name}"

    @staticmethod
    def slack_part(t) -> str:
        """The variable part of abs-integral term ``t``'s slacks."""
        return f"s_{t.name}"

    # --- the scheme's coefficients ---------------------------------------------------------
    @cached_property
    def _coefficients(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        tau = ca.collocation_points(self.degree, self.scheme)
        C, D, B = ca.collocation_coeff(tau)
        return (
            np.asarray(tau, dtype=float),
            np.asarray(C, dtype=float),
            np.asarray(D, dtype=float).ravel(),
            np.asarray(B, dtype=float).ravel(),
        )

    @property
    def tau(self) -> np.ndarray:
        """(d,) normalised collocation times in (0, 1]."""
        return self._coefficients[0]

    @property
    def C(self) -> np.ndarray:
        """(d+1, d) differentiation coefficients."""
        return self._coefficients[1]

    @property
    def D(self) -> np.ndarray:
        """(d+1,) continuity coefficients."""
        return self._coefficients[2]

    @property
    def B(self) -> np.ndarray:
        """(d,) quadrature weights."""
        return self._coefficients[3]

    # --- the grid --------------------------------------------------------------------------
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
        return (k + np.tile(self.tau, self.N)) / self.N

    @cached_property
    def t_cols(self) -> np.ndarray:
        return np.concatenate([self.t_mesh, self.t_coll])

    def coll_col(self, k: int, j: int) -> int:
        """Column of collocation point j (0-based) of interval k."""
        return self.N + 1 + k * self.d + j

    @cached_property
    def _traj(self) -> tuple[np.ndarray, np.ndarray]:
        inner = [j for j in range(self.d) if self.tau[j] < 1 - 1e-12]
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
        """Columns of the trajectory points, in time order."""
        return self._traj[0]

    @property
    def traj_ctrl(self) -> np.ndarray:
        """Interval whose control holds at each trajectory point."""
        return self._traj[1]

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
        """Columns of the constraint points."""
        return self._con[0]

    @property
    def coll_ctrl(self) -> np.ndarray:
        """Interval of each collocation point, (N d,)."""
        return np.repeat(np.arange(self.N), self.d)

    @cached_property
    def _extra(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(tau, ctrl, weights) of the check points: normalised times, interval, and the Lagrange
        weights (n_extra, d+1) of the interval's nodes [0, tau_1..tau_d]."""
        if self.extra_points == 0:
            return np.zeros(0), np.zeros(0, dtype=int), np.zeros((0, self.d + 1))
        nodes = np.concatenate([[0.0], self.tau])
        taus = np.linspace(0, 1, self.extra_points + 2)[1:-1]
        L = np.ones((taus.size, nodes.size))
        for r in range(nodes.size):
            for q in range(nodes.size):
                if q != r:
                    L[:, r] *= (taus - nodes[q]) / (nodes[r] - nodes[q])
        k = np.repeat(np.arange(self.N), taus.size)
        return (k + np.tile(taus, self.N)) / self.N, k, np.tile(L, (self.N, 1))

    @cached_property
    def point_t(self) -> np.ndarray:
        """Normalised times of the path points (constraint points, then check points)."""
        return np.concatenate([self.t_cols[self.con_cols], self._extra[0]])

    @cached_property
    def point_ctrl(self) -> np.ndarray:
        return np.concatenate([self._con[1], self._extra[1]]).astype(int)

    @cached_property
    def interval_reads(self) -> tuple[np.ndarray, np.ndarray]:
        """(cols (Mc, d+1), weights (Mc, d+1)): each constraint point as a combination of its
        interval's columns [mesh k, coll (k, 1..d)] (:attr:`staged`): itself, or the interval's end
        sum_r D[r] X_r for the next mesh point."""
        nc, d = self.con_cols.size, self.d
        k = self.point_ctrl[:nc]
        cols = np.hstack([k[:, None], self.N + 1 + k[:, None] * d + np.arange(d)])
        W = (cols == self.con_cols[:, None]).astype(float)
        end = self.con_cols == k + 1
        W[end] = self.D
        return cols, W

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

    # --- the variables ---------------------------------------------------------------------
    @cached_property
    def shapes(self) -> dict[str, tuple[int, int]]:
        """The variable parts and their shapes, in the order of the variable vector. Every mesh
        point is a variable, also under Radau (where it equals the last collocation point):
        eliminating them was measured to cost IPOPT iterations and save no time."""
        N, d, nz = self.N, self.d, self.nz
        shapes = [("Zk", (nz, N + 1)), ("Zc", (nz, N * d)), ("W", (self.nw, N)), ("T", (1, N if self.free_T else 0))]
        shapes += [(self.peak_part(t), (1, N)) for t in self.peak_terms]
        shapes += [(self.slack_part(t), (n, N * d)) for t, n in zip(self.slack_terms, self.slack_rows)]
        if self.staged and self.sweep:  # the angle swept up to each mesh point [rad], a stage state
            shapes.append(("sweep", (1, N + 1)))
        return dict(shapes)

    @cached_property
    def offset(self) -> dict[str, int]:
        """Where each variable part starts in the variable vector."""
        out, o = {}, 0
        for name, (r, c) in self.shapes.items():
            out[name] = o
            o += r * c
        return out

    @property
    def nv(self) -> int:
        return sum(r * c for r, c in self.shapes.values())

    def size(self, name: str) -> int:
        r, c = self.shapes[name]
        return r * c

    def index(self, name: str) -> np.ndarray:
        """Indices in V of part ``name``, in its storage order."""
        return self.offset[name] + np.arange(self.size(name))

    def column_index(self, c: int) -> np.ndarray:
        """Indices in V of state column ``c`` (mesh points 0..N, then collocation points)."""
        base = self.offset["Zk"] + c * self.nz if c <= self.N else self.offset["Zc"] + (c - self.N - 1) * self.nz
        return base + np.arange(self.nz)

    def slack_index(self, t) -> np.ndarray:
        """(N d, n) indices in V of abs-integral term ``t``'s slacks at each collocation point."""
        r, c = self.shapes[self.slack_part(t)]
        return self.offset[self.slack_part(t)] + np.arange(r * c).reshape(c, r)

    def pack(self, **parts) -> np.ndarray:
        """Variable vector (nv,) from named parts (:attr:`shapes`; broadcast); missing parts are zero."""
        out = []
        for name, shape in self.shapes.items():
            v = np.asarray(parts.get(name, np.zeros(shape)), dtype=float)
            out.append(np.broadcast_to(v, shape).ravel(order="F"))
        return np.concatenate(out)

    def unpack(self, v) -> dict[str, np.ndarray]:
        """Named parts of a variable vector (inverse of :meth:`pack`)."""
        v = np.asarray(v, dtype=float).ravel()
        return {
            name: v[self.offset[name] : self.offset[name] + r * c].reshape((r, c), order="F")
            for name, (r, c) in self.shapes.items()
        }


def structure_of(
    problem: Problem,
    scheme: str,
    degree: int,
    N: int,
    dynamics: str,
    build: str,
    ipopt: dict,
    xi_guard: float | None = None,
    extra_points: int = 0,
    staged: bool = False,
) -> Structure:
    """The structure of ``problem`` under the given transcription settings."""
    if scheme not in SCHEMES:
        raise ValueError(f"unknown collocation scheme {scheme!r}; choose 'legendre' or 'radau'")
    if degree < 1:
        raise ValueError("the collocation degree must be at least 1")
    m, b, spec = problem.model, problem.bounds, problem.path
    active = problem.objective.terms()
    terms = tuple(t.name for t in objectives.TERMS if t.name in active)
    needs = [t for t in terms if objectives.get(t).needs_path]
    if needs and spec is None:
        raise ValueError(f"problem {problem.name!r}: a {needs[0]} objective needs a path")
    angles = effective_angles(problem, xi_guard)
    shapes = tuple(c.shape() for c in path_constraints(problem_constraints(problem, angles)))
    objective = dataclasses.replace(problem.objective, **{t.name: 0.0 for t in objectives.TERMS})
    q = PointQuantities(ca.SX.sym("P", m.nu), ca.SX.sym("u", m.nu), ca.SX(0), ca.SX(0), False)
    slack_rows = tuple(
        objectives.get(t).abs_rows(objective, q).numel()
        for t in terms
        if objectives.get(t).form(objective) == "abs_integral"
    )
    return Structure(
        model=m.name,
        params=tuple(sorted(m.params.as_dict().items())),
        nx=m.nx,
        nu=m.nu,
        scheme=scheme,
        degree=degree,
        N=N,
        dynamics=dynamics,
        extra_points=extra_points,
        build=build,
        free_T=problem.horizon.free,
        continuous=b.tau_rate is not None,
        angle_names=tuple(sorted(angles)),
        path_constraints=shapes,
        bc0=tuple(n for n in problem.initial if depends_on_control(m, n)),
        bcT=tuple(problem.terminal_conditions()),
        path=None if spec is None else spec.path,
        path_error=None if spec is None else spec.error,
        signed_error=spec is not None and signed_error(spec),
        sweep=sweeps(problem),
        terms=terms,
        slack_rows=slack_rows,
        objective=objective,
        ipopt=tuple(sorted(ipopt.items())),
        staged=staged,
        attitude=() if problem.terminal_attitude is None else tuple(float(c) for c in problem.terminal_attitude),
    )

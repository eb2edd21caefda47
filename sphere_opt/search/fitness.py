"""Fitness of a whole GA population from one batched, compiled RK4 rollout.

Per generation the population's genes are decoded (:mod:`.encoding`), every candidate is rolled
out in **one** call of a compiled, ``map``-ped Function (the :class:`~sphere_opt.dynamics.simulate.RK4Rollout`
rollout followed by the model's ``report`` on the rollout grid), and the objectives and
constraints are taken from :func:`~sphere_opt.core.metrics.compute_metrics` and
:func:`~sphere_opt.core.metrics.constraint_violations` on the batch, the same definitions every
solver reports.

* **Speed.** The rollout and the report are compiled together as one native Function, mapped
  over the population with threads, and evaluated through CasADi's ``Function.buffer`` on
  preallocated NumPy arrays, so no DM conversion is paid (converting the states of 20 rollouts
  of 1,500 steps cost more than computing them). Only the report quantities the metrics need
  are output.
* **Robust rollouts.** The ODE is guarded: once a state leaves a box (a shell or joint rate
  above ``max_rate`` [rad/s], a position beyond ``max_position`` [m]) its derivative is set to
  zero, so a blown-up candidate costs no more than a good one and stays finite. A candidate
  with a non-finite value or a state outside the box is *failed*: it gets the worst fitness
  (F = ``WORST_F``, every constraint ``WORST_G``) and is counted; the run goes on.
* **Constraints, normalised** (pymoo's g <= 0, feasibility first). Inequalities are scaled by
  their bound: tau by max|tau bound|, tau_rate, power, power_sum and path_tolerance by their
  limits, angles by 1 rad. Equalities (boundary conditions ``bc:<q>@0/T`` and the swept angle)
  become |h| - eps <= 0, divided by eps: g = |h| / eps - 1, with eps = ``eq_tol`` (or a per
  quantity ``bc_tol``) and ``sweep_tol`` [rad]. Each constraint object says which
  (``Constraint.ga_scale``, :mod:`sphere_opt.core.constraints`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..core.attitude import QUAT_NAMES
from ..core.constraints import problem_constraints
from ..core.encoding import Encoding
from ..core.metrics import compute_metrics, constraint_violations
from ..core.motion import Motion
from ..core.problem import Problem
from ..core.trajectory import Trajectory
from ..dynamics.compile import compile_function
from ..dynamics.simulate import RK4Rollout
from ..models.base import Model, named_function

WORST_F = 1e10  # objective of a failed rollout
WORST_G = 1e6  # every normalised constraint of a failed rollout


@dataclass(frozen=True)
class FitnessSettings:
    """dt: RK4 step [s] (the step count is round(T_max / dt)); compiled; n_threads;
    eq_tol, bc_tol, sweep_tol: equality tolerances; max_rate [rad/s], max_position [m]: the
    range outside which a rollout counts as failed."""

    dt: float = 0.02
    compiled: bool = True
    n_threads: int = 2
    eq_tol: float = 0.01
    bc_tol: dict | None = None
    sweep_tol: float = 0.05
    max_rate: float = 50.0
    max_position: float = 1000.0


def state_limits(model: Model, max_rate: float, max_position: float) -> dict[int, float]:
    """The range box: state index -> limit on |x_i| (states not listed are free): the shell and
    joint rates (the states in rad/s, by the model's ``state_units``) max_rate [rad/s], and the
    states that measure the distance travelled (``model.position_scale``: x and y [m], or phi
    [rad] with x = -Rs phi) max_position [m]."""
    out = {}
    for i, (name, unit) in enumerate(zip(model.state_names, model.state_units)):
        if unit == "rad/s":
            out[i] = max_rate
        elif name in model.position_scale:
            out[i] = max_position / model.position_scale[name]
    return out


def guarded_model(model: Model, max_rate: float, max_position: float) -> Model:
    """A copy of ``model`` whose ODE right-hand side is zero outside the range box (:func:`state_limits`)."""
    x, u = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu)
    ok = ca.SX(1)
    for i, lim in state_limits(model, max_rate, max_position).items():
        ok = ca.logic_and(ok, ca.fabs(x[i]) < lim)
    ode = named_function("ode", {"x": x, "u": u}, {"xdot": ca.if_else(ok, model.ode(x, u), 0)})
    return dataclasses.replace(model, ode=ode)


def needed_report(problem: Problem) -> tuple[str, ...]:
    """Report quantities the metrics and constraints of ``problem`` read, in report order."""
    need = {"x", "y", *(q for m in problem.model.motors for q in (m.torque, m.power))}
    need |= set(problem.initial) | set(problem.terminal_conditions()) | set(problem.bounds.angles)
    need |= {"contact_N", "contact_Fx", "contact_Fy"} if problem.bounds.friction is not None else set()
    need |= set(QUAT_NAMES) if problem.terminal_attitude is not None else set()
    return tuple(n for n in problem.model.report_names if n in need)


class BatchRollout:
    """RK4 rollouts of many (p, T) candidates from the problem's x0, with report outputs.

    ``evaluate(P, T)`` -> (rep dict name -> (B, N+1), t (B, N+1), state max|.| (B, nx)).
    """

    def __init__(self, problem: Problem, encoding: Encoding, s: FitnessSettings):
        self.problem, self.settings = problem, s
        model = problem.model
        T_ref = float(problem.horizon.T_max if problem.horizon.free else problem.horizon.T)
        self.n_steps = max(1, int(round(T_ref / s.dt)))
        self.law = encoding.law
        # the rollout (RK4Rollout's mapaccum), then the report on its grid, compiled as ONE
        # native Function: a thread map of that parallelises (one calling two externals did not)
        self.rollout = RK4Rollout(
            guarded_model(model, s.max_rate, s.max_position),
            self.law,
            self.n_steps,
            compiled=False,
            n_threads=s.n_threads,
        )
        self.names = needed_report(problem)
        x, u = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu)
        out = model.report.call({"x": x, "u": u})
        point = ca.Function("ga_report", [x, u], [ca.vertcat(*[out[k] for k in self.names])])
        n = self.n_steps + 1
        x0 = ca.MX.sym("x0", model.nx)
        p, T = ca.MX.sym("p", self.law.n_params), ca.MX.sym("T")
        X, U, _ = self.rollout.fn(x0, p, T)
        R = point.map(n)(X, U)
        amax = ca.vertcat(*[ca.mmax(ca.fabs(X[i, :])) for i in range(model.nx)])
        fn = ca.Function(
            f"ga_{model.name}_{self.law.n_params}_{self.n_steps}_{len(self.names)}",
            [x0, p, T],
            [R.T, amax],
            ["x0", "p", "T"],
            ["R", "amax"],
        )
        self.fn = compile_function(fn) if s.compiled else fn
        self.x0 = model.normalize_state(problem.x0)
        self._buffers: dict[int, tuple] = {}

    def _buffer(self, B: int):
        if B not in self._buffers:
            F = self.fn.map(B, "thread", self.settings.n_threads)
            fb, call = F.buffer()
            nx, npar, n, nr = self.problem.model.nx, self.law.n_params, self.n_steps + 1, len(self.names)
            arrs = {
                "x0": np.tile(self.x0, B),
                "p": np.zeros(npar * B),
                "T": np.zeros(B),
                "R": np.zeros(n * nr * B),
                "amax": np.zeros(nx * B),
            }
            # CasADi's stubs want set_arg(i, buffer, size); it takes the buffer alone, as its examples do
            for i, k in enumerate(("x0", "p", "T")):
                fb.set_arg(i, memoryview(arrs[k]))  # type: ignore[call-arg, arg-type]
            for i, k in enumerate(("R", "amax")):
                fb.set_res(i, memoryview(arrs[k]))  # type: ignore[call-arg, arg-type]
            self._buffers[B] = (fb, call, arrs)
        return self._buffers[B]

    def evaluate(self, P: np.ndarray, T: np.ndarray):
        P = np.atleast_2d(P)
        B = P.shape[0]
        fb, call, a = self._buffer(B)
        a["p"][:] = P.ravel()  # candidate-contiguous = CasADi's column-major (np, B)
        a["T"][:] = T
        call()
        if fb.ret() != 0:
            raise RuntimeError(f"batched rollout failed with return code {fb.ret()}")
        n, nr = self.n_steps + 1, len(self.names)
        R = a["R"].reshape(B, nr, n)
        rep = {k: R[:, i, :].copy() for i, k in enumerate(self.names)}
        t = np.linspace(0.0, 1.0, n)[None, :] * np.asarray(T, dtype=float)[:, None]
        return rep, t, a["amax"].reshape(B, -1).copy()

    def trajectory(self, p, T: float) -> Trajectory:
        """One RK4 rollout (CasADi's VM) as a Trajectory of the problem's model. The guard does not
        act inside the range box, so for a valid candidate this is the plain RK4 rollout."""
        X, U, W = self.rollout.fn(self.x0, np.asarray(p, dtype=float), T)
        return Trajectory(
            self.problem.model, np.linspace(0, T, self.n_steps + 1), np.asarray(X), np.asarray(U), np.asarray(W).ravel()
        )


class Constraints:
    """The problem's constraints (``sphere_opt.core.constraints``) and their normalisation:
    g = v / scale - offset (each constraint's ``ga_scale``)."""

    def __init__(self, problem: Problem, s: FitnessSettings):
        cons = problem_constraints(problem)
        self.keys = tuple(c.name for c in cons)
        scale, offset = zip(*(c.ga_scale(s) for c in cons))
        self.scale, self.offset = np.array(scale, dtype=float), np.array(offset, dtype=float)

    # how far a replay may cross a bound, cap or tolerance (an inequality) and keep it, in units of
    # its scale: the plan promised it, so only the replay's integration error is allowed
    BOUND_TOL = 1e-6

    def kept(self, G: np.ndarray, slack: float) -> np.ndarray:
        """Whether normalised constraint values ``G`` (..., n_g) of a replay keep the plan's
        promises: every equality within its tolerance plus ``slack`` (a replay differs from the
        RK4 grid by the integration error), every inequality within :attr:`BOUND_TOL`."""
        limit = self.replay_limits(slack)
        out: np.ndarray = np.all(G <= limit, axis=-1)
        return out

    def replay_limits(self, slack: float) -> np.ndarray:
        """The largest normalised value each constraint may take on a replay (:meth:`kept`)."""
        return np.where(self.offset != 0, slack, self.BOUND_TOL)

    def normalised(self, viol: dict) -> np.ndarray:
        """(B, n_g) from constraint_violations output (arrays of shape (B,) or ())."""
        V = np.stack([np.asarray(viol[k], dtype=float) for k in self.keys], axis=-1)
        return V / self.scale - self.offset

    def describe(self) -> dict:
        return {
            k: {"scale": float(s), "equality_tolerance": bool(o)} for k, s, o in zip(self.keys, self.scale, self.offset)
        }


@dataclass
class Evaluation:
    """A batch's fitness. F (B, n_obj), G (B, n_g), failed (B,), metrics (the objectives' metrics and
    ``objective``, the problem's, from compute_metrics, batched), P (B, n_params), T (B,)."""

    F: np.ndarray
    G: np.ndarray
    failed: np.ndarray
    metrics: dict
    P: np.ndarray
    T: np.ndarray

    @property
    def cv(self) -> np.ndarray:
        return np.sum(np.maximum(self.G, 0.0), axis=1)


class BatchFitness:
    """Objectives and constraints of gene arrays; counts evaluations and failures.

    objectives: metric names of :func:`compute_metrics` to minimise (``objective`` is the
    problem's weighted objective). ``G`` has the problem's constraints then ``rollout`` (0 when
    the rollout succeeded).
    """

    def __init__(
        self,
        problem: Problem,
        encoding: Encoding,
        s: FitnessSettings,
        objectives=("objective",),
        rollout: BatchRollout | None = None,
    ):
        self.problem, self.encoding, self.settings = problem, encoding, s
        self.objectives = tuple(objectives)
        self.metric_names = frozenset(self.objectives) | {"objective"}  # what the search reads
        n = 4
        dummy = {k: np.zeros((1, n)) for k in problem.model.report_names}
        have = compute_metrics(problem, dummy, np.linspace(1, 2, n)[None, :])
        missing = [k for k in self.objectives if k not in have]
        if missing:
            raise ValueError(
                f"objective {missing[0]!r} is not a metric of problem {problem.name!r}"
                f"{' (it has no path)' if problem.path is None else ''}"
            )
        self.rollout = rollout or BatchRollout(problem, encoding, s)
        self.constraints = Constraints(problem, s)
        self.limits = state_limits(problem.model, s.max_rate, s.max_position)
        self.n_constr = len(self.constraints.keys) + 1
        self.n_evals = 0
        self.n_failed = 0
        self.n_calls = 0
        self.n_repair_rollouts = 0  # rollouts spent by the optional repair (not evaluations)
        self._seen: dict[bytes, tuple] = {}  # genes -> (objective, cv, failed, F row, G row)

    def evaluate(self, Z) -> Evaluation:
        Z = np.atleast_2d(np.asarray(Z, dtype=float))
        P, T = self.encoding.decode(Z)
        rep, t, amax = self.rollout.evaluate(P, T)
        failed = ~np.all([np.all(np.isfinite(v), axis=1) for v in rep.values()], axis=0)
        failed |= ~np.all(np.isfinite(amax), axis=1)
        for i, lim in self.limits.items():
            failed |= amax[:, i] >= lim
        with np.errstate(all="ignore"):
            motion = Motion(self.problem, rep, t)  # path errors and violations computed once per batch
            m = compute_metrics(self.problem, rep, t, motion, self.metric_names)
            G = self.constraints.normalised(motion.violations)
            F = np.stack([np.asarray(m[k], dtype=float) for k in self.objectives], axis=1)
        failed |= ~np.all(np.isfinite(F), axis=1) | ~np.all(np.isfinite(G), axis=1)
        F[failed] = WORST_F
        G[failed] = WORST_G
        G = np.column_stack([G, np.where(failed, WORST_G, 0.0)])
        self.n_evals += Z.shape[0]
        self.n_failed += int(failed.sum())
        self.n_calls += 1
        ev = Evaluation(F, G, failed, m, P, T)
        obj = np.where(failed, WORST_F, np.asarray(m["objective"], dtype=float))
        for z, o, c, f, Fi, Gi in zip(Z, obj, ev.cv, failed, F, G):
            self._seen[z.tobytes()] = (float(o), float(c), bool(f), Fi, Gi)
        return ev

    def lookup(self, Z) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(problem objective, cv, failed) of already evaluated genes (NaN where unknown)."""
        rows = [
            self._seen.get(np.asarray(z, dtype=float).tobytes(), (np.nan, np.nan, False))[:3] for z in np.atleast_2d(Z)
        ]
        a = np.array(rows, dtype=float).reshape(-1, 3)
        return a[:, 0], a[:, 1], a[:, 2].astype(bool)

    def recall(self, Z) -> tuple[np.ndarray, np.ndarray]:
        """(F (B, n_obj), G (B, n_g)) of genes evaluated and not pruned since (KeyError otherwise):
        a scalarised search's optimum on the true objectives and constraints, no rollout spent."""
        rows = [self._seen[np.asarray(z, dtype=float).tobytes()] for z in np.atleast_2d(Z)]
        return np.array([r[3] for r in rows]), np.array([r[4] for r in rows])

    def prune(self, keep) -> None:
        """Forget the records of genes other than ``keep`` (the surviving population)."""
        keys = {np.asarray(z, dtype=float).tobytes() for z in np.atleast_2d(keep)}
        self._seen = {k: v for k, v in self._seen.items() if k in keys}

    @property
    def failed_fraction(self) -> float:
        return self.n_failed / self.n_evals if self.n_evals else 0.0

    def replay_constraints(self, traj: Trajectory) -> np.ndarray:
        """Normalised constraints (n_g,) of one trajectory (e.g. a CVODES replay), on its measured
        samples (a replay's dense copy)."""
        mt = traj.measured
        viol = constraint_violations(self.problem, mt.report, mt.t)
        return self.constraints.normalised(viol)

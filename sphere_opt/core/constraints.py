"""The constraints of a problem as data: one object per constraint, read by every solver.

Each :class:`Constraint` has a ``name`` (the key of :func:`sphere_opt.core.metrics.constraint_violations`,
of the GA's constraint columns, and of the collocation NLP's row blocks), a ``kind``
(``boundary``: a condition at t = 0 or T; ``bound``: on the torques, a variable bound of the
NLPs; ``path``: at every point of the motion; ``terminal``: on the whole motion, the swept
angle) and ``where`` it applies, and:

* ``violation(motion)``: the NumPy violation, >= 0 (0 when satisfied), in its own units, on a
  :class:`~sphere_opt.core.motion.Motion` (batched like the metrics);
* ``ga_scale(settings)``: the GA's normalisation ``(scale, offset)``, g = v / scale - offset
  (an equality becomes |h| / eps - 1 <= 0);
* for a ``path`` constraint, ``rank`` (its rows' place among a point's rows in the NLP) and
  ``parts``: the row blocks it adds at a point, each ``(block name, rows(q, model))``, with
  ``nlp_bounds(context)`` their (lo, hi), one pair per part;
* for ``boundary`` and ``terminal`` constraints, ``nlp_bounds`` likewise (one part, the name).

:func:`problem_constraints` lists a problem's constraints, in the order of its violation keys
(with ``angles``, the angle bounds an NLP enforces, its xi guard included). The structure of an
NLP keeps :meth:`Constraint.shape` (the constraint without its numbers), so that one built NLP
serves other numbers. Names are built here and nowhere parsed: code that needs a constraint's
quantity, end or kind reads the object's fields.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, TypeAlias

import casadi as ca
import numpy as np

from . import attitude
from .objectives.base import sum_combinations
from .paths import Circle
from .problem import Problem

if TYPE_CHECKING:
    from .motion import Motion

Rows: TypeAlias = Callable[[Any, Any], Any]  # rows(q, model): CasADi rows from a point's quantities and the model
Interval: TypeAlias = tuple[Any, Any]  # (lo, hi) of a row block: floats, or arrays (one entry per point)

INF = np.inf
JOIN_EPS = 1e-12  # a point at the join time counts as joined [s]


@dataclass(frozen=True)
class BoundsContext:
    """What the NLP bounds of a solve read: the problem, the path points' times t_points [s]
    (for the join time), and whether the path error has a signed form."""

    problem: Problem
    t_points: np.ndarray
    signed: bool


class GaTolerances(Protocol):
    """The GA settings that :meth:`Constraint.ga_scale` reads."""

    @property
    def eq_tol(self) -> float: ...
    @property
    def bc_tol(self) -> Mapping[str, float] | None: ...
    @property
    def sweep_tol(self) -> float: ...


@dataclass(frozen=True)
class Constraint:
    """Base of the constraints (module docstring)."""

    kind = ""
    rank = 0

    @property
    def where(self) -> str:
        return ""

    @property
    def name(self) -> str:
        raise NotImplementedError

    def violation(self, motion: Motion) -> np.ndarray:
        raise NotImplementedError

    def ga_scale(self, settings: GaTolerances) -> tuple[float, float]:
        return 1.0, 0.0

    def shape(self) -> Constraint:
        """The constraint without its numbers (what decides the NLP's structure)."""
        return dataclasses.replace(self, **{f.name: None for f in dataclasses.fields(self) if f.metadata.get("number")})

    @property
    def parts(self) -> tuple[tuple[str, Rows], ...]:
        return ()

    def nlp_bounds(self, ctx: BoundsContext) -> tuple[Interval, ...]:
        raise NotImplementedError

    def backed_off(self, problem: Problem, margin: float) -> Problem:
        """``problem`` with this constraint tightened by ``margin`` [its own unit]: the
        inequalities (kinds ``bound`` and ``path``), which an NLP meets at its points and an
        open-loop replay may cross between them, can be; the others cannot."""
        raise ValueError(f"constraint {self.name} cannot be tightened")


def _bounds(problem: Problem, **changes: Any) -> Problem:
    return dataclasses.replace(problem, bounds=dataclasses.replace(problem.bounds, **changes))


def _tightened(name: str, value: float, margin: float) -> float:
    """``value - margin``, a cap still positive; ValueError when the margin leaves nothing."""
    if not margin < 0.5 * value:
        raise ValueError(f"{name}: a margin of {margin:.3g} leaves too little of {value:.3g}")
    return value - margin


def _number() -> Any:
    """A number field of a constraint. Typed as the number it holds in a problem's constraints;
    it is None only in the copies without numbers (:meth:`Constraint.shape`, the NLP's
    structure), of which nothing reads the numbers."""
    return dataclasses.field(default=None, metadata={"number": True})


def _torques(motion: Motion) -> list[np.ndarray]:
    """The torques of the model's motors, from the report."""
    return [motion.rep[m.torque] for m in motion.problem.model.motors]


def contact_weight(problem: Problem) -> float:
    """The robot's weight (Ms + Mp) g [N], the scale of the contact forces."""
    p = problem.model.params
    return (p.Ms + p.Mp) * p.g


def friction_violation(problem: Problem, rep: Mapping[str, np.ndarray], mu: float) -> np.ndarray:
    """max over t of (|F_t| - mu N) / ((Ms + Mp) g), clipped at 0: zero when the contact force
    stays in the friction cone at every sample, positive when it leaves it, and positive
    whatever mu when N < 0 (the shell would have to be pulled down onto the ground)."""
    F = np.hypot(rep["contact_Fx"], rep["contact_Fy"])
    out: np.ndarray = (np.max(F - mu * rep["contact_N"], axis=-1) / contact_weight(problem)).clip(0)
    return out


def _excess(a: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """max over t of how far samples ``a`` leave [lo, hi], clipped at 0."""
    out: np.ndarray = np.max(np.maximum(a - hi, lo - a), axis=-1).clip(0)
    return out


@dataclass(frozen=True)
class BoundaryCondition(Constraint):
    """Report quantity ``quantity`` equals ``value`` at t = 0 (``at="0"``) or t = T (``at="T"``)."""

    quantity: str
    at: str
    value: float = _number()
    kind = "boundary"

    @property
    def where(self) -> str:
        return f"t = {self.at}"

    @property
    def name(self) -> str:
        return f"bc:{self.quantity}@{self.at}"

    def violation(self, motion: Motion) -> np.ndarray:
        out: np.ndarray = np.abs(motion.rep[self.quantity][..., 0 if self.at == "0" else -1] - self.value)
        return out

    def ga_scale(self, settings: GaTolerances) -> tuple[float, float]:
        return float((settings.bc_tol or {}).get(self.quantity, settings.eq_tol)), 1.0

    def nlp_bounds(self, ctx: BoundsContext | None, tol: float = 0.0) -> tuple[Interval, ...]:
        return ((self.value - tol, self.value + tol),)


@dataclass(frozen=True)
class AttitudeCondition(Constraint):
    """The shell's attitude at T equals the unit quaternion ``target`` (w, x, y, z), either sign.
    Violation: the geodesic angle [rad] (:func:`.attitude.geodesic_angle`); in the NLPs the three
    rows of :func:`.attitude.error_rows` (= 0), made from the target, which is therefore part of
    the NLP's structure (not a number field: another target is another NLP)."""

    target: tuple[float, ...] = ()
    at = "T"
    kind, where, name, quantity = "boundary", "t = T", "attitude@T", "attitude"

    def violation(self, motion: Motion) -> np.ndarray:
        q = np.stack([motion.rep[n][..., -1] for n in attitude.QUAT_NAMES])
        return attitude.geodesic_angle(np.asarray(self.target), q)

    def ga_scale(self, settings: GaTolerances) -> tuple[float, float]:
        return float((settings.bc_tol or {}).get(self.quantity, settings.eq_tol)), 1.0

    def rows(self, quat: Any) -> Any:
        """The NLP rows (3,) at the final state's quaternion ``quat`` (4,)."""
        return attitude.error_rows(self.target, quat)

    def nlp_bounds(self, ctx: BoundsContext | None, tol: float = 0.0) -> tuple[Interval, ...]:
        return ((-tol, tol),)


def attitude_conditions(problem: Problem) -> tuple[AttitudeCondition, ...]:
    """The problem's attitude condition at T, if it has one."""
    q = problem.terminal_attitude
    return () if q is None else (AttitudeCondition(tuple(float(c) for c in q)),)


@dataclass(frozen=True)
class TorqueBound(Constraint):
    """lo <= tau_i <= hi on every motor [N m] (a variable bound of the NLPs)."""

    lo: float = _number()
    hi: float = _number()
    kind, where, name = "bound", "every point", "tau"

    def violation(self, motion: Motion) -> np.ndarray:
        out: np.ndarray = np.max([_excess(tk, self.lo, self.hi) for tk in _torques(motion)], axis=0)
        return out

    def ga_scale(self, settings: GaTolerances) -> tuple[float, float]:
        return max(abs(self.lo), abs(self.hi)) or 1.0, 0.0

    def backed_off(self, problem: Problem, margin: float) -> Problem:
        # shooting meets it on its grid only, and a spline may overshoot between grid points; a
        # side on which a torque boundary condition sits stays (the pinned value must hold)
        _tightened(self.name, 0.5 * (self.hi - self.lo), margin)
        torques = {m.torque for m in problem.model.motors}
        conds = {**problem.initial, **problem.terminal_conditions()}
        pinned = [v for q, v in conds.items() if q in torques]
        lo = self.lo if any(np.isclose(v, self.lo) for v in pinned) else self.lo + margin
        hi = self.hi if any(np.isclose(v, self.hi) for v in pinned) else self.hi - margin
        return _bounds(problem, tau=(lo, hi))


@dataclass(frozen=True)
class SlewBound(Constraint):
    """|dtau_i/dt| <= rate [N m/s] (the NLPs' torque-rate bound)."""

    rate: float = _number()
    kind, where, name = "bound", "every point", "tau_rate"

    def violation(self, motion: Motion) -> np.ndarray:
        t = motion.t
        rates = [np.max(np.abs(np.diff(tk, axis=-1) / np.diff(t, axis=-1)), axis=-1) for tk in _torques(motion)]
        out: np.ndarray = (np.max(rates, axis=0) - self.rate).clip(0)
        return out

    def ga_scale(self, settings: GaTolerances) -> tuple[float, float]:
        return self.rate or 1.0, 0.0

    def backed_off(self, problem: Problem, margin: float) -> Problem:
        # shooting bounds the difference quotient on its grid; a spline's slope peaks between
        return _bounds(problem, tau_rate=_tightened(self.name, self.rate, margin))


@dataclass(frozen=True)
class AngleBound(Constraint):
    """lo <= angle <= hi [rad] for report quantity ``quantity``; the GA scales it by 1 rad."""

    quantity: str
    lo: float = _number()
    hi: float = _number()
    kind, where, rank = "path", "every point", 10

    @property
    def name(self) -> str:
        return f"angle:{self.quantity}"

    def violation(self, motion: Motion) -> np.ndarray:
        return _excess(motion.rep[self.quantity], self.lo, self.hi)

    @property
    def parts(self) -> tuple[tuple[str, Rows], ...]:
        return ((self.name, lambda q, model: q.angles[self.quantity]),)

    def nlp_bounds(self, ctx: BoundsContext) -> tuple[Interval, ...]:
        return ((self.lo, self.hi),)

    def backed_off(self, problem: Problem, margin: float) -> Problem:
        half = _tightened(self.name, 0.5 * (self.hi - self.lo), margin)
        mid = 0.5 * (self.hi + self.lo)
        angles = {**problem.bounds.angles, self.quantity: (mid - half, mid + half)}
        return _bounds(problem, angles=angles)


@dataclass(frozen=True)
class PowerCap(Constraint):
    """|P_i| <= cap [W] on each motor."""

    cap: float = _number()
    kind, where, name, rank = "path", "every point", "power", 20

    def violation(self, motion: Motion) -> np.ndarray:
        out: np.ndarray = (motion.peak_power("each") - self.cap).clip(0)
        return out

    def ga_scale(self, settings: GaTolerances) -> tuple[float, float]:
        return self.cap or 1.0, 0.0

    @property
    def parts(self) -> tuple[tuple[str, Rows], ...]:
        return ((self.name, lambda q, model: q.power),)

    def nlp_bounds(self, ctx: BoundsContext) -> tuple[Interval, ...]:
        return ((-self.cap, self.cap),)

    def backed_off(self, problem: Problem, margin: float) -> Problem:
        return _bounds(problem, power=_tightened(self.name, self.cap, margin))


@dataclass(frozen=True)
class FrictionCone(Constraint):
    """|F_t| <= mu N at every point (which rules out N < 0). Violation: max over t of
    (|F_t| - mu N) / ((Ms + Mp) g), a fraction of the robot's weight. In the NLPs: N >= 0 and
    |F_t|^2 / N^2 <= mu^2, two row blocks."""

    mu: float = _number()
    kind, where, name, rank = "path", "every point", "friction", 30

    def violation(self, motion: Motion) -> np.ndarray:
        return friction_violation(motion.problem, motion.rep, self.mu)

    @property
    def parts(self) -> tuple[tuple[str, Rows], ...]:
        return (
            ("contact_normal", lambda q, model: q.contact(model)[0]),
            ("friction", lambda q, model: _friction_ratio(*q.contact(model))),
        )

    def nlp_bounds(self, ctx: BoundsContext) -> tuple[Interval, ...]:
        return (0.0, INF), (-INF, self.mu**2)

    def backed_off(self, problem: Problem, margin: float) -> Problem:
        return _bounds(
            problem, friction=_tightened(self.name, self.mu, margin)
        )  # the violation is about mu's (|F_t| / N, N ~ weight)


def _friction_ratio(N: Any, F: Any) -> Any:
    return ca.sumsqr(F) / N**2


@dataclass(frozen=True)
class PowerSumCap(Constraint):
    """|P1| + |P2| <= cap [W], as the smooth rows +-P1 +-P2 <= cap."""

    cap: float = _number()
    kind, where, name, rank = "path", "every point", "power_sum", 40

    def violation(self, motion: Motion) -> np.ndarray:
        out: np.ndarray = (motion.peak_power("sum") - self.cap).clip(0)
        return out

    def ga_scale(self, settings: GaTolerances) -> tuple[float, float]:
        return self.cap or 1.0, 0.0

    @property
    def parts(self) -> tuple[tuple[str, Rows], ...]:
        return ((self.name, lambda q, model: sum_combinations(q.power)),)

    def nlp_bounds(self, ctx: BoundsContext) -> tuple[Interval, ...]:
        return ((-INF, self.cap),)

    def backed_off(self, problem: Problem, margin: float) -> Problem:
        return _bounds(problem, power_sum=_tightened(self.name, self.cap, margin))


@dataclass(frozen=True)
class PathTolerance(Constraint):
    """path error <= tol [m] for t >= join_time [s] (|e| <= tol on the signed error when it has
    one, else e^2 <= tol^2)."""

    tol: float = _number()
    join_time: float = _number()
    kind, where, name, rank = "path", "t >= join_time", "path_tolerance", 60

    def violation(self, motion: Motion) -> np.ndarray:
        err, t = motion.path_error, motion.t
        assert err is not None  # a problem with a path tolerance has a path
        late = np.broadcast_to(t >= self.join_time - JOIN_EPS, err.shape)
        out: np.ndarray = (np.max(np.where(late, err, 0.0), axis=-1) - self.tol).clip(0)
        return out

    def ga_scale(self, settings: GaTolerances) -> tuple[float, float]:
        return self.tol or 1.0, 0.0

    @property
    def parts(self) -> tuple[tuple[str, Rows], ...]:
        return ((self.name, lambda q, model: q.errs if q.signed else q.err2),)

    def nlp_bounds(self, ctx: BoundsContext) -> tuple[Interval, ...]:
        tol, late = self.tol, ctx.t_points >= self.join_time - JOIN_EPS
        return (
            (np.where(late, -tol if ctx.signed else -INF, -INF), np.where(late, tol if ctx.signed else tol**2, INF)),
        )

    def backed_off(self, problem: Problem, margin: float) -> Problem:
        assert problem.path is not None  # a path tolerance is a path's
        return dataclasses.replace(
            problem, path=dataclasses.replace(problem.path, tolerance=_tightened(self.name, self.tol, margin))
        )


@dataclass(frozen=True)
class Sweep(Constraint):
    """The polar angle swept about the circle's centre equals ``turns`` = 2 pi laps [rad]."""

    turns: float = _number()
    kind, where, name = "terminal", "whole motion", "sweep"

    def violation(self, motion: Motion) -> np.ndarray:
        swept = motion.swept_angle
        assert swept is not None  # a problem with a sweep has a circle
        out: np.ndarray = np.abs(swept - self.turns)
        return out

    def ga_scale(self, settings: GaTolerances) -> tuple[float, float]:
        return settings.sweep_tol, 1.0

    def nlp_bounds(self, ctx: BoundsContext | None, tol: float = 0.0) -> tuple[Interval, ...]:
        return ((self.turns - tol, self.turns + tol),)


def boundary_conditions(problem: Problem) -> tuple[BoundaryCondition, ...]:
    """The initial conditions (at "0"), then the terminal ones with the steady-arrival ones (at "T")."""
    return tuple(BoundaryCondition(q, "0", v) for q, v in problem.initial.items()) + tuple(
        BoundaryCondition(q, "T", v) for q, v in problem.terminal_conditions().items()
    )


def sweeps(problem: Problem) -> bool:
    """Whether the problem constrains the swept angle (a circle with ``sweep``; other paths sweep nothing)."""
    spec = problem.path
    return spec is not None and spec.sweep and isinstance(spec.path, Circle)


def effective_angles(problem: Problem, xi_guard: float | None) -> dict[str, tuple[float, float]]:
    """The problem's angle bounds [rad], plus |angle| <= xi_guard on the model's ``guard_angle``
    (xi on the full model: the NLPs' guard against its singularity at xi = +-90 deg)."""
    out = dict(problem.bounds.angles)
    g = problem.model.guard_angle
    if xi_guard is not None and g is not None:
        lo, hi = out.get(g, (-np.inf, np.inf))
        out[g] = (max(lo, -xi_guard), min(hi, xi_guard))
    return out


def problem_constraints(
    problem: Problem, angles: dict[str, tuple[float, float]] | None = None
) -> tuple[Constraint, ...]:
    """The constraints of ``problem``, in the order of its violation keys: boundary conditions,
    attitude, tau, tau_rate, angles, power, power_sum, friction, path_tolerance, sweep. ``angles``: the
    angle bounds in force, if not the problem's own (an NLP's, with its xi guard)."""
    b, spec = problem.bounds, problem.path
    out: list[Constraint] = [*boundary_conditions(problem), *attitude_conditions(problem), TorqueBound(*b.tau)]
    if b.tau_rate is not None:
        out.append(SlewBound(b.tau_rate))
    out += [AngleBound(k, lo, hi) for k, (lo, hi) in (b.angles if angles is None else angles).items()]
    if b.power is not None:
        out.append(PowerCap(b.power))
    if b.power_sum is not None:
        out.append(PowerSumCap(b.power_sum))
    if b.friction is not None:
        out.append(FrictionCone(b.friction))
    if spec is not None and spec.tolerance is not None:
        out.append(PathTolerance(spec.tolerance, spec.join_time))
    if spec is not None and sweeps(problem):
        assert isinstance(spec.path, Circle)  # sweeps() said so
        out.append(Sweep(2 * np.pi * spec.path.laps))
    return tuple(out)


def path_constraints(constraints: Iterable[Constraint]) -> tuple[Constraint, ...]:
    """The ``path`` constraints among ``constraints``, in NLP row order (rank, then name)."""
    return tuple(sorted((c for c in constraints if c.kind == "path"), key=lambda c: (c.rank, c.name)))


def by_name(constraints: Iterable[Constraint]) -> dict[str, Constraint]:
    return {c.name: c for c in constraints}


def replay_breaks(problem: Problem, motion: Motion, tol: float) -> dict[str, float]:
    """The inequalities (kinds ``bound`` and ``path``: the torque and slew bounds, angle bounds,
    caps, the path tolerance) that ``motion``, a replay of a plan, breaks by more than ``tol``
    [each one's unit], with their violations: a plan whose replay breaks one of them is no
    success, however well the NLP met it at its points. The one check of these promises for
    collocation and shooting (the equalities have tolerances of their own)."""
    out = {}
    for c in problem_constraints(problem):
        if c.kind in ("bound", "path"):
            v = float(np.max(motion.violations[c.name]))
            if v > tol:
                out[c.name] = v
    return out


def backed_off(problem: Problem, margins: Mapping[str, float]) -> Problem:
    """``problem`` with each named inequality tightened by its margin (:meth:`Constraint.backed_off`)."""
    by = {c.name: c for c in problem_constraints(problem)}
    for name, m in margins.items():
        problem = by[name].backed_off(problem, m)
    return problem


def widened(
    problem: Problem, margins: Mapping[str, float], breaks: Mapping[str, float]
) -> tuple[Problem, dict[str, float]]:
    """The back-off step of a plan whose replay ``breaks`` inequalities (:func:`replay_breaks`):
    each broken one's margin grown by twice its breach (the margins add up over rounds), and
    ``problem`` with the new margins (:func:`backed_off`); ValueError when a margin would leave
    less than half of its bound."""
    wider = {**margins, **{k: margins.get(k, 0.0) + 2 * v for k, v in breaks.items()}}
    return backed_off(problem, wider), wider

"""The `Problem` type: model, horizon, boundary conditions, bounds, path and objective.

A Problem holds no solver state. Solvers (``sphere_opt.solvers``) turn it into a
:class:`~sphere_opt.io.result.Result`; switching solver is one argument of
:func:`sphere_opt.solve`.

Boundary conditions are written on the model's *report* quantities (``x``, ``v``,
``a_shell``, ``alpha``, ``tau1``, ...), so the same mechanism serves every model.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, make_dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import attitude, objectives
from .errors import ConfigError
from .paths import Path
from .torques import ControlLaw

if TYPE_CHECKING:
    from ..models.base import Model

# Limits on a problem's numbers, in SI units, checked before any NLP is built (ill-posed numbers
# otherwise surface as CasADi's "LBX <= UBX violated", a singular matrix or an OverflowError).
LIMIT = 1e6  # largest |value|: a metre-sized robot needs no more, and squares of it (1e12) keep float64 sane
LEAST = 1e-6  # least length, mass, inertia or gravity: smaller ones make the mass matrix numerically singular
T_LEAST = 1e-3  # least horizon [s]: a twentieth of the default grid step (0.02 s), below it no grid fits


def within(value: float) -> float:
    """``value`` when finite and within :data:`LIMIT`; ValueError saying why otherwise."""
    if not np.isfinite(value):
        raise ValueError(f"must be a finite number, got {value}")
    if abs(value) > LIMIT:
        raise ValueError(f"must be within +-{LIMIT:g} (SI units): larger values overflow the solvers' arithmetic")
    return value


def physical(value: float) -> float:
    """A length, mass, inertia or gravity: within :data:`LIMIT` and at least :data:`LEAST`."""
    within(value)
    if not value >= LEAST:
        raise ValueError(f"must be at least {LEAST:g} (SI units): a smaller one makes the dynamics singular")
    return value


def duration(value: float) -> float:
    """A horizon [s]: within :data:`LIMIT` and at least :data:`T_LEAST`."""
    within(value)
    if not value >= T_LEAST:
        raise ValueError(f"must be at least {T_LEAST:g} s: a shorter horizon holds no step of any solver's grid")
    return value


def _number(value: Any, where: str, *, positive: bool = False, least: float | None = None) -> float:
    """``value`` as a float within the limits, else a ConfigError naming ``where`` (a problem file's key)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: expected a number, got {value!r}") from None
    try:
        within(v)
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    if positive and not v > 0:
        raise ConfigError(f"{where}: must be positive, got {v:g}")
    if least is not None and not v >= least:
        raise ConfigError(f"{where}: must be at least {least:g}, got {v:g}")
    return v


def _interval(pair: Any, where: str) -> None:
    """A (lo, hi) of finite numbers with lo < hi, else a ConfigError naming ``where``."""
    try:
        lo, hi = pair
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: expected (lo, hi), got {pair!r}") from None
    lo, hi = _number(lo, f"{where}.0"), _number(hi, f"{where}.1")
    if not lo < hi:
        raise ConfigError(f"{where}: must satisfy lo < hi, got [{lo:g}, {hi:g}]")


@dataclass(frozen=True)
class Horizon:
    """Final time [s]: fixed at ``T`` (``free=False``), or a decision in [T_min, T_max] that
    starts from ``T``."""

    T: float
    free: bool = False
    T_min: float = 0.0
    T_max: float = 0.0

    def __post_init__(self) -> None:
        _number(self.T, "horizon.T", least=T_LEAST)
        if self.free:
            lo = _number(self.T_min, "horizon.T_min", least=T_LEAST)
            hi = _number(self.T_max, "horizon.T_max", least=T_LEAST)
            if not lo < hi:
                raise ConfigError(f"horizon: a free horizon needs T_min < T_max, got {lo:g} and {hi:g}")
            if not lo <= self.T <= hi:
                raise ConfigError(f"horizon.guess: {self.T:g} s is outside [T_min, T_max] = [{lo:g}, {hi:g}] s")


@dataclass(frozen=True)
class Bounds:
    """Bounds, None where absent.

    tau: (lo, hi) on every motor torque [N m]. tau_rate: max |dtau/dt| [N m/s] (slew limit).
    angles: report name -> (lo, hi) [rad], e.g. ``alpha`` (planar) or ``lam``, ``xi`` (full).
    power: max |tau_i * rate_i| on each motor [W]. power_sum: max of |P1| + |P2| [W].
    friction: the ground's friction coefficient mu: the contact force must stay in the cone
    |F_t| <= mu N at every instant (which also rules out N < 0, the shell leaving the ground).
    """

    tau: tuple[float, float] = (-6.0, 6.0)
    tau_rate: float | None = None
    angles: dict[str, tuple[float, float]] = field(default_factory=dict)
    power: float | None = None
    power_sum: float | None = None
    friction: float | None = None

    def __post_init__(self) -> None:
        _interval(self.tau, "bounds.tau")
        for name in ("tau_rate", "power", "power_sum", "friction"):
            if getattr(self, name) is not None:
                _number(getattr(self, name), f"bounds.{name}", positive=True)
        if not isinstance(self.angles, Mapping):
            raise ConfigError(f"bounds.angles: expected a mapping name -> (lo, hi), got {type(self.angles).__name__}")
        for name, pair in self.angles.items():
            _interval(pair, f"bounds.angles.{name}")


@dataclass(frozen=True)
class PathSpec:
    """A path to follow.

    error: ``radial`` (distance to the path) or ``reference`` (distance to the reference point
    moving uniformly along it). tolerance: max error [m] enforced for t >= join_time [s], or
    None. sweep: require the polar angle swept about the circle's centre to equal
    2 pi laps (the circle's own ``laps``), i.e. "once around".
    """

    path: Path
    error: str = "radial"
    tolerance: float | None = None
    join_time: float = 0.0
    sweep: bool = True

    def __post_init__(self) -> None:
        if self.error not in ("radial", "reference"):
            raise ConfigError(f"path.error: must be radial or reference, got {self.error!r}")
        if self.tolerance is not None:
            _number(self.tolerance, "path.tolerance", positive=True)
        _number(self.join_time, "path.join_time", least=0.0)


def _objective_type() -> type:
    """The Objective dataclass, from the objective-term registry (``sphere_opt.core.objectives``): a
    weight per term (0 switches it off), then the terms' own options."""
    fields: list[tuple[str, type, Any]] = [(t.name, float, field(default=0.0)) for t in objectives.TERMS]
    fields += [(name, str, field(default=default)) for name, _, default in objectives.options()]

    def terms(self: Any) -> dict[str, float]:
        """The active terms: name -> weight (nonzero), in registry order."""
        return {t.name: getattr(self, t.name) for t in objectives.TERMS if getattr(self, t.name)}

    def check(self: Any) -> None:
        for t in objectives.TERMS:
            _number(getattr(self, t.name), f"objective.{t.name}", least=0.0)

    doc = "Weighted sum of terms; weights of 0 switch a term off.\n\n" + "\n".join(
        f"{t.name} [{t.unit}]: {t.description}." for t in objectives.TERMS
    )
    return make_dataclass(
        "Objective",
        fields,
        frozen=True,
        namespace={"terms": terms, "__post_init__": check, "__doc__": doc, "__module__": __name__},
    )


if TYPE_CHECKING:

    @dataclass(frozen=True)
    class Objective:
        """What the type checker knows of the Objective dataclass, whose fields (a weight per term,
        the terms' options) come from the registry at run time."""

        def __init__(self, **fields: Any) -> None: ...
        def __getattr__(self, name: str) -> Any: ...
        def terms(self) -> dict[str, float]: ...
else:
    Objective = _objective_type()


def zero_norms(model: Model, conds: Mapping[str, float]) -> dict[str, tuple[str, ...]]:
    """The conditions of ``conds`` that hold a norm at zero (the full model's speed ``v``:
    ``model.norms``), each with the components it is the norm of."""
    norms: Mapping[str, tuple[str, ...]] = getattr(model, "norms", {})
    return {q: norms[q] for q, v in conds.items() if q in norms and v == 0}


def zero_norms_as_components(model: Model, conds: Mapping[str, float]) -> dict[str, float]:
    """``conds`` with each condition "a norm = 0" (:func:`zero_norms`) written as its components
    = 0 (``vx``, ``vy``): the same motions, but the norm's gradient is singular at zero (IPOPT
    stops at its first iteration on a NaN, or crawls on a degenerate row), its components' are
    not. Other conditions are kept, in their order."""
    zeros = zero_norms(model, conds)
    out: dict[str, float] = {}
    for q, v in conds.items():
        if q in zeros:
            out.update({c: 0.0 for c in zeros[q] if c not in conds})
        else:
            out[q] = v
    return out


@dataclass(frozen=True)
class Problem:
    """An optimal-control problem on a robot model.

    Attributes:
        name: identifier (the YAML file stem).
        model: the robot model.
        x0: initial state, shape (nx,), consistent with the rolling constraint.
        horizon: the final time, fixed or free.
        initial: extra conditions at t = 0 on report quantities (e.g. ``{"tau1": 0}``).
        terminal: conditions at t = T on report quantities (e.g. ``{"x": 5, "v": 1.5}``).
        steady_arrival: also require at T the pendulum at rest relative to the vertical and zero
            torque, so that the robot keeps its speed after T (``model.steady``).
        bounds, path, objective: see their types.
        law, law_params: prescribed torques (a simulation problem), or None.
        choices: the documented modelling choices, copied into results.
        solver: the solver :func:`sphere_opt.solve` uses when none is named (None: ``simulate``
            for prescribed torques, else ``collocation``).
        solver_options: solver name -> that solver's ``Options`` (a problem file's solver
            sections); :func:`sphere_opt.solve` uses them unless given other options.
        source: the validated problem-file data this problem was built from (written into
            result.json, so that :meth:`Result.load` can rebuild the problem), or None.
        initial_attitude: the shell's attitude at t = 0, written into x0's quaternion (a model
            with ``quat_slice``), or None (x0's own); terminal_attitude: the attitude required at
            T, or None. Either a unit quaternion (4,) (w, x, y, z), a rotation matrix (3, 3) or a
            mapping (:func:`sphere_opt.core.attitude.quaternion`); kept as the unit quaternion.
    """

    name: str
    model: Model
    x0: np.ndarray
    horizon: Horizon
    initial: dict[str, float] = field(default_factory=dict)
    terminal: dict[str, float] = field(default_factory=dict)
    steady_arrival: bool = False
    bounds: Bounds = field(default_factory=Bounds)
    path: PathSpec | None = None
    objective: Objective = field(default_factory=Objective)
    law: ControlLaw | None = None
    law_params: np.ndarray | None = None
    choices: tuple[str, ...] = ()
    solver: str | None = None
    solver_options: Mapping[str, Any] = field(default_factory=dict)
    source: Mapping[str, Any] | None = None
    initial_attitude: Any = None
    terminal_attitude: Any = None

    def __post_init__(self) -> None:
        """Check what a problem file's schema checks, for a Problem built in Python: ConfigErrors
        in the file's vocabulary (keys such as ``horizon.T``, ``terminal.x``)."""
        m = self.model
        if m is None or not hasattr(m, "report_names") or not hasattr(m, "nx"):
            raise ConfigError(f"model: expected a sphere_opt model (sphere_opt.models.build_model), got {m!r}")
        for name, kind in (("horizon", Horizon), ("bounds", Bounds), ("objective", Objective)):
            if not isinstance(getattr(self, name), kind):
                raise ConfigError(f"{name}: expected a {kind.__name__}, got {type(getattr(self, name)).__name__}")
        if self.path is not None and not isinstance(self.path, PathSpec):
            raise ConfigError(f"path: expected a PathSpec or None, got {type(self.path).__name__}")
        try:
            x0 = np.asarray(self.x0, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"x0: expected {m.nx} numbers (the model's state), got {self.x0!r}") from None
        if x0.shape != (m.nx,):
            raise ConfigError(f"x0: expected {m.nx} numbers (model {m.name}'s state), got shape {x0.shape}")
        if not np.all(np.isfinite(x0)) or np.any(np.abs(x0) > LIMIT):
            raise ConfigError(f"x0: every state value must be finite and within +-{LIMIT:g}, got {x0.tolist()}")
        for name in ("initial_attitude", "terminal_attitude"):
            spec = getattr(self, name)
            if spec is None:
                continue
            if getattr(m, "quat_slice", None) is None:
                raise ConfigError(f"attitude: model {m.name} has no shell attitude (only the full 3-D model has)")
            where = "attitude." + name.split("_")[0]  # the file's key (attitude.initial, attitude.terminal)
            object.__setattr__(self, name, attitude.quaternion(spec, where))
        if self.initial_attitude is not None:
            x0 = x0.copy()
            x0[m.quat_slice] = self.initial_attitude
        object.__setattr__(self, "x0", x0)  # a list given in Python is the array the solvers index
        valid = set(m.report_names)
        for sect in ("initial", "terminal"):
            conds = getattr(self, sect)
            if not isinstance(conds, Mapping):
                raise ConfigError(f"{sect}: expected a mapping quantity -> value, got {type(conds).__name__}")
            bad = sorted(set(conds) - valid, key=str)
            if bad:
                raise ConfigError(
                    f"{sect}: unknown quantity {bad[0]!r} for model {m.name}; choose from {sorted(valid)}"
                )
            for k, v in conds.items():
                _number(v, f"{sect}.{k}")
        for name in self.bounds.angles:
            if name not in valid:
                raise ConfigError(f"bounds.angles: {name!r} does not exist in model {m.name}")
        for name in ("initial", "terminal"):
            conds = getattr(self, name)
            regular = zero_norms_as_components(self.model, conds)
            if regular != conds:
                object.__setattr__(self, name, regular)

    def terminal_conditions(self) -> dict[str, float]:
        """Terminal conditions including the steady-arrival ones."""
        out = dict(self.terminal)
        if self.steady_arrival:
            out.update(self.model.steady)
        return out

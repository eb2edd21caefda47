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

from . import objectives
from .paths import Path
from .torques import ControlLaw

if TYPE_CHECKING:
    from ..models.base import Model


@dataclass(frozen=True)
class Horizon:
    """Final time [s]: fixed at ``T`` (``free=False``), or a decision in [T_min, T_max] that
    starts from ``T``."""

    T: float
    free: bool = False
    T_min: float = 0.0
    T_max: float = 0.0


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


def _objective_type() -> type:
    """The Objective dataclass, from the objective-term registry (``sphere_opt.core.objectives``): a
    weight per term (0 switches it off), then the terms' own options."""
    fields: list[tuple[str, type, Any]] = [(t.name, float, field(default=0.0)) for t in objectives.TERMS]
    fields += [(name, str, field(default=default)) for name, _, default in objectives.options()]

    def terms(self: Any) -> dict[str, float]:
        """The active terms: name -> weight (nonzero), in registry order."""
        return {t.name: getattr(self, t.name) for t in objectives.TERMS if getattr(self, t.name)}

    doc = "Weighted sum of terms; weights of 0 switch a term off.\n\n" + "\n".join(
        f"{t.name} [{t.unit}]: {t.description}." for t in objectives.TERMS
    )
    return make_dataclass(
        "Objective", fields, frozen=True, namespace={"terms": terms, "__doc__": doc, "__module__": __name__}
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


def zero_norms_as_components(model: Model, conds: Mapping[str, float]) -> dict[str, float]:
    """``conds`` with each condition "a norm = 0" (the full model's speed ``v``: ``model.norms``)
    written as its components = 0 (``vx``, ``vy``): the same motions, but the norm's gradient is
    singular at zero (IPOPT stops at its first iteration on a NaN, or crawls on a degenerate row),
    its components' are not. Other conditions are kept, in their order."""
    norms = getattr(model, "norms", {})
    out: dict[str, float] = {}
    for q, v in conds.items():
        if q in norms and v == 0:
            out.update({c: 0.0 for c in norms[q] if c not in conds})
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

    def __post_init__(self) -> None:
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

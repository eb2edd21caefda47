"""The solver registry: the one list of solvers.

Everything that names solvers reads it: the problem file's solver sections and its ``solver:``
key (:mod:`sphere_opt.io.config`), :func:`sphere_opt.solve`, the command line's ``--solver``
choices, ``validate``, ``schema`` and ``compare``.

A solver is one module in ``sphere_opt/solvers/`` that defines

* ``Options``: a pydantic model (unknown keys are errors; every field with a description and a
  unit), which is also the problem file's section for the solver;
* ``solve(problem, options, guess=None, progress=False[, callback=None]) -> Result``;

and may define ``NAME`` (default: the module's name), ``SECTION`` (its problem-file key,
default ``NAME``), ``WARM_START = False`` when a ``guess`` means nothing to it,
``applies(problem) -> bool`` (default: the problem chooses its own torques) for ``compare``,
``defaults_from(cfg) -> dict``: defaults its section inherits from other parts of the file (the
shooting solver takes the ``ga`` section's torque family), and the hooks the studies and the size
guard call: ``costs(problem, options) -> list[Cost]`` (what a run holds and computes, beyond its
output grid), ``phase_times(result) -> dict`` (build_s, solve_s, replay_s) and
``compare_runs(problem, large) -> list[(label, options changes)]`` (the runs ``compare`` makes of
it; default one run as configured).
To add a solver, write the module and add its module name to :data:`MODULES`: one line.

This module is the one place that names solvers: besides :data:`MODULES`, :data:`DEFAULTS` (the
solver of a problem that names none), :data:`HYBRID` and :data:`GAP` (the runs ``compare`` sets
against each other).
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from types import ModuleType
from typing import TYPE_CHECKING, Annotated, Any

from pydantic import AfterValidator, BaseModel, ConfigDict, Field

if TYPE_CHECKING:
    from ..core.problem import Problem
    from ..core.result import Result

# The registered solver modules, in the order ``compare`` runs them and the CLI lists them.
MODULES = (
    "simulation",
    "polynomial",
    "ga",
    "shooting",
    "collocation",
    "triangle",
)

# The solver of a problem that names none, by the problem's kind.
DEFAULTS = {"simulate": "simulate", "optimize": "collocation"}
# compare's hybrid run: (label, solver, the solver whose best result warm-starts it).
HYBRID = ("hybrid", "collocation", "ga")
# compare's gap: the rows of the first solver measured against the optimum of the second.
GAP = ("ga", "collocation")


def _ordered(bounds: tuple[float, float]) -> tuple[float, float]:
    if not bounds[0] < bounds[1]:  # crossed bounds reach IPOPT as "LBX <= UBX violated"
        raise ValueError(f"must be (lo, hi) with lo < hi, got {list(bounds)}")
    return bounds


# The type of an option that is a range (lo, hi): finite (the Options' config), lo < hi.
Interval = Annotated[tuple[float, float], AfterValidator(_ordered)]


@dataclass(frozen=True)
class Cost:
    """One part of a run's size (:func:`sphere_opt.io.guard.estimate`): ``values`` numbers held at
    once, ``bytes_per_value`` bytes each (copies and text included), and ``steps`` model steps of
    work; ``what`` says what, in a phrase."""

    what: str
    values: float = 0.0
    bytes_per_value: float = 32.0  # a float64 held ~2x (arrays, report dict) plus its CSV text (~14 chars)
    steps: float = 0.0


def values_per_sample(model) -> int:
    """Numbers one sample of a trajectory holds: state, torques, report, time and work."""
    return model.nx + model.nu + len(model.report_names) + 2


def final_time_bound(problem) -> float:
    """The longest horizon the problem allows [s]: T, or T_max when the horizon is free."""
    h = problem.horizon
    return float(h.T_max if h.free else h.T)


class SolverOptions(BaseModel):
    """Base of the solvers' ``Options``: frozen, unknown keys are errors. As a mapping (``**opts``,
    ``dict(opts)``) it gives the fields set explicitly, i.e. the problem file's section as
    written, so that ``{**cfg.ga, "n_gen": 5}`` is a section with one change. Every float of every
    solver's options is finite (``allow_inf_nan=False``, inherited): YAML reads ``inf`` or ``nan``
    without a dot as a string, which pydantic would otherwise turn into a non-finite float."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    def keys(self):
        return self.model_fields_set

    def __getitem__(self, key: str):
        return getattr(self, key)


class ReplayCheckOptions(SolverOptions):
    """The CVODES replay and its check, shared by the solvers over the GA's torque family (the GA,
    shooting): the replay's tolerances, and the slack its equalities get."""

    replay_rtol: Annotated[float, Field(gt=0, lt=1)] = Field(
        1e-9, description="CVODES relative tolerance of the replay [-]"
    )
    replay_atol: Annotated[float, Field(gt=0, lt=1)] = Field(
        1e-11, description="CVODES absolute tolerance of the replay [state units]"
    )
    replay_slack: Annotated[float, Field(ge=0)] = Field(
        0.05,
        description="how far the replay may miss a boundary condition or the sweep, normalised by its tolerance "
        "[-]; bounds, caps and path tolerances must hold on the replay",
    )


class BackOffOptions(SolverOptions):
    """The back-off of the gradient solvers (collocation, shooting): how far a replay may cross an
    inequality the plan met at its points, and how many times to plan again with a margin
    (:func:`sphere_opt.core.constraints.widened`)."""

    back_off: Annotated[int, Field(ge=0, le=6, strict=True)] = Field(
        3,
        description="back-off: when the replay breaks a bound, cap or path tolerance that the plan met at its "
        "points, solve again with that constraint tightened by twice the breach (the margins add "
        "up), warm-started, at most this many times [-] (0: off); each round is in stats.back_off",
    )
    replay_bound_tol: Annotated[float, Field(gt=0, le=1e-2)] = Field(
        1e-6,
        description="how far the replay may cross an inequality (torque and slew bounds, angle bounds, caps, "
        "the path tolerance) and still keep it [each constraint's unit: N m, N m/s, rad, W, m, the friction "
        "ratio]",
    )


@dataclass(frozen=True)
class SolverSpec:
    """What the registry knows of one solver: its name, its problem-file section, its Options
    model and its solve function, whether it takes a guess and a callback, and ``applies``, the
    test of whether it can solve a problem (``compare`` runs the solvers that apply)."""

    name: str
    section: str
    Options: type[BaseModel]
    solve: Callable[..., Result]
    module: ModuleType
    warm_start: bool
    callback: bool
    applies: Callable[[Problem], bool]
    costs: Callable[[Problem, Any], list[Cost]]
    phase_times: Callable[[Result], dict[str, Any]]
    compare_runs: Callable[[Problem, dict[str, int] | None], list[tuple[str, dict[str, Any]]]]

    @property
    def seeded(self) -> bool:
        """Whether the solver takes a random seed (its Options have ``seed``)."""
        return "seed" in self.Options.model_fields


def _spec(module_name: str) -> SolverSpec:
    mod = importlib.import_module(f"{__package__}.{module_name}")
    name = getattr(mod, "NAME", module_name)
    return SolverSpec(
        name=name,
        section=getattr(mod, "SECTION", name),
        Options=mod.Options,
        solve=mod.solve,
        module=mod,
        warm_start=getattr(mod, "WARM_START", True),
        callback="callback" in inspect.signature(mod.solve).parameters,
        applies=getattr(mod, "applies", _optimizes),
        costs=getattr(mod, "costs", _no_costs),
        phase_times=getattr(mod, "phase_times", _no_phases),
        compare_runs=getattr(mod, "compare_runs", _one_run(name)),
    )


def _optimizes(problem) -> bool:
    """The default ``applies``: the problem leaves its torques to the solver."""
    return problem.law is None


def _no_costs(problem: Problem, options: Any) -> list[Cost]:
    return []


def _no_phases(result: Result) -> dict[str, Any]:
    return {}


def _one_run(name: str) -> Callable[[Problem, dict[str, int] | None], list[tuple[str, dict[str, Any]]]]:
    """The default ``compare_runs``: one run, as the problem file configures it."""

    def runs(problem: Problem, large: dict[str, int] | None = None) -> list[tuple[str, dict[str, Any]]]:
        return [(name, {})]

    return runs


@cache
def specs() -> tuple[SolverSpec, ...]:
    """Every registered solver, in :data:`MODULES` order (imported on first use)."""
    return tuple(_spec(m) for m in MODULES)


def names() -> tuple[str, ...]:
    """The solver names, in registry order."""
    return tuple(s.name for s in specs())


def default_name(kind: str) -> str:
    """The solver of a problem of ``kind`` (``simulate``, ``optimize``) that names none."""
    return DEFAULTS[kind]


def get(name: str) -> SolverSpec:
    """The solver called ``name``; ValueError naming the choices otherwise."""
    for s in specs():
        if s.name == name:
            return s
    raise ValueError(f"unknown solver {name!r}; choose one of {', '.join(names())}")

"""The solver registry: the one list of solvers.

Everything that names solvers reads it: the problem file's solver sections and its ``solver:``
key (:mod:`sphere_opt.io.config`), :func:`sphere_opt.solve`, the command line's ``--solver``
choices, ``validate``, ``schema`` and ``compare``.

A solver is one module in ``sphere_opt/solvers/`` that defines

* ``Options``: a pydantic model (unknown keys are errors; every field with a description and a
  unit), which is also the problem file's section for the solver;
* ``solve(problem, options, guess=None, progress=False[, callback=None]) -> Result``;

and may define ``NAME`` (default: the module's name), ``SECTION`` (its problem-file key,
default ``NAME``), ``WARM_START = False`` when a ``guess`` means nothing to it, and
``applies(problem) -> bool`` (default: the problem chooses its own torques) for ``compare``, and
``defaults_from(cfg) -> dict``: defaults its section inherits from other parts of the file (the
shooting solver takes the ``ga`` section's torque family).
To add a solver, write the module and add its module name to :data:`MODULES`: one line.
"""
from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from types import ModuleType
from typing import TYPE_CHECKING

from pydantic import BaseModel, ConfigDict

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
)


class SolverOptions(BaseModel):
    """Base of the solvers' ``Options``: frozen, unknown keys are errors. As a mapping (``**opts``,
    ``dict(opts)``) it gives the fields set explicitly, i.e. the problem file's section as
    written, so that ``{**cfg.ga, "n_gen": 5}`` is a section with one change."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    def keys(self):
        return self.model_fields_set

    def __getitem__(self, key: str):
        return getattr(self, key)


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


def _spec(module_name: str) -> SolverSpec:
    mod = importlib.import_module(f"{__package__}.{module_name}")
    name = getattr(mod, "NAME", module_name)
    return SolverSpec(name=name, section=getattr(mod, "SECTION", name), Options=mod.Options, solve=mod.solve,
                      module=mod, warm_start=getattr(mod, "WARM_START", True),
                      callback="callback" in inspect.signature(mod.solve).parameters,
                      applies=getattr(mod, "applies", _optimizes))


def _optimizes(problem) -> bool:
    """The default ``applies``: the problem leaves its torques to the solver."""
    return problem.law is None


@cache
def specs() -> tuple[SolverSpec, ...]:
    """Every registered solver, in :data:`MODULES` order (imported on first use)."""
    return tuple(_spec(m) for m in MODULES)


def names() -> tuple[str, ...]:
    """The solver names, in registry order."""
    return tuple(s.name for s in specs())


def get(name: str) -> SolverSpec:
    """The solver called ``name``; ValueError naming the choices otherwise."""
    for s in specs():
        if s.name == name:
            return s
    raise ValueError(f"unknown solver {name!r}; choose one of {', '.join(names())}")

"""Checks before a run: its size, estimated before anything is allocated or built, and its
output folder.

:func:`estimate` counts, from the problem and the solver's options alone, the values a run
holds at once (samples of the output grid, RK4 grids of a GA population, the NLP's points,
each times the values stored per sample) and the work it does (RK4 steps over all
generations and runs). :func:`check_size` refuses a run above :class:`Limits` with a message
that gives the estimate and the limit; the command line's ``--max-memory`` and ``--max-work``
raise them. :func:`check_output` refuses an output folder that cannot be written, before the
solve.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ..core.errors import RunRefused
from ..dynamics.simulate import MEASURE_DT
from ..solvers import registry
from ..solvers.registry import Cost, final_time_bound, values_per_sample


@dataclass(frozen=True)
class Limits:
    """Largest run allowed: ``memory_gb`` [GB, 1e9 bytes] held at once, ``work`` model
    evaluations (RK4 steps, output samples, NLP points x IPOPT iterations are not counted)."""

    memory_gb: float = 4.0
    work: float = 2e10


@dataclass(frozen=True)
class Estimate:
    """``memory`` [bytes] and ``work`` [RK4 steps] of a run, with what dominates each."""

    memory: float
    memory_what: str
    work: float
    work_what: str


def estimate(problem, solver: str, options) -> Estimate:
    """Memory and work of running ``solver`` with ``options`` on ``problem``, from their sizes:
    the output grid's, the CVODES motion's measuring samples (its dense copy, every
    ``MEASURE_DT`` or output step, breakpoints not counted; held as floats, not CSV text), and the
    solver's own (its ``costs`` hook, :mod:`sphere_opt.solvers.registry`)."""
    model, T = problem.model, final_time_bound(problem)
    per = values_per_sample(model)
    n_out = T / options.output_dt + 1
    n_dense = T / min(MEASURE_DT, options.output_dt) + 1
    costs = [
        Cost(
            f"{n_out:.3g} output samples (T = {T:g} s / output_dt = {options.output_dt:g} s) x {per} values",
            values=n_out * per,
        ),
        Cost(f"{n_out:.3g} output samples", steps=n_out),
        Cost(
            f"{n_dense:.3g} measuring samples of the CVODES motion x {per} values",
            values=n_dense * per,
            bytes_per_value=16.0,
        ),
        *registry.get(solver).costs(problem, options),
    ]
    mem, mem_what = max((c.values * c.bytes_per_value, c.what) for c in costs if c.values)
    work, work_what = max((c.steps, c.what) for c in costs if c.steps)
    return Estimate(mem, mem_what, work, work_what)


def check_size(problem, solver: str, options, limits: Limits = Limits()) -> Estimate:
    """:func:`estimate`, raising :class:`RunRefused` when it exceeds ``limits``."""
    est = estimate(problem, solver, options)
    if est.memory > limits.memory_gb * 1e9:
        raise RunRefused(
            f"{problem.name}: the {solver} run would hold about {_gb(est.memory)} "
            f"({est.memory_what}); the limit is {_gb(limits.memory_gb * 1e9)} "
            f"(raise it with --max-memory)"
        )
    if est.work > limits.work:
        raise RunRefused(
            f"{problem.name}: the {solver} run would take about {est.work:.3g} model steps "
            f"({est.work_what}); the limit is {limits.work:.3g} (raise it with --max-work)"
        )
    return est


def _gb(b: float) -> str:
    return f"{b / 1e9:.3g} GB"


def check_output(out: Path, force: bool) -> None:
    """Refuse, before solving, an output folder that is a file, lies under a file, cannot be
    created or written, or exists and is not empty, unless ``force`` and it is a result folder
    (it holds a result.json) that does not contain the current folder."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise RunRefused(f"--out {out}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()):
        if not force:
            raise RunRefused(f"--out {out}: exists and is not empty; use --force to replace it whole")
        if not (out / "result.json").exists():
            raise RunRefused(f"--out {out}: not a result folder (no result.json); --force replaces only those")
        if Path.cwd().resolve().is_relative_to(out.resolve()):
            raise RunRefused(f"--out {out}: holds the current folder; --force would delete it")
    parent = out.absolute().parent
    base = parent
    while not base.exists():
        base = base.parent
    if not base.is_dir():
        raise RunRefused(f"--out {out}: {base} is a file, not a folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise RunRefused(f"--out {out}: {base} is not writable")

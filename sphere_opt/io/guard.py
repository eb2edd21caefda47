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

BYTES_PER_VALUE = 32  # a float64 held ~2x (arrays, report dict) plus its CSV text (~14 chars)
GA_BYTES_PER_VALUE = 24  # a rollout batch: states, torques, work and report arrays, each float64, ~3 copies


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


def _values_per_sample(model) -> int:
    return model.nx + model.nu + len(model.report_names) + 2  # + t and work


def _horizon(problem) -> float:
    h = problem.horizon
    return float(h.T_max if h.free else h.T)


def estimate(problem, solver: str, options) -> Estimate:
    """Memory and work of running ``solver`` with ``options`` on ``problem``, from their sizes."""
    model, T = problem.model, _horizon(problem)
    per = _values_per_sample(model)
    n_out = T / options.output_dt + 1
    parts = [(n_out * per * BYTES_PER_VALUE, f"{n_out:.3g} output samples (T = {T:g} s / output_dt = "
                                              f"{options.output_dt:g} s) x {per} values")]
    works = [(n_out, f"{n_out:.3g} output samples")]
    if solver == "simulate" and options.method == "rk4":
        steps = T / options.dt
        parts.append((steps * per * BYTES_PER_VALUE, f"{steps:.3g} RK4 steps (dt = {options.dt:g} s) x {per} values"))
        works.append((steps, f"{steps:.3g} RK4 steps"))
    elif solver == "ga":
        steps = max(1.0, T / options.dt)
        pop = float(options.pop_size)
        parts.append((pop * (steps + 1) * per * GA_BYTES_PER_VALUE,
                      f"population {pop:.3g} x {steps:.3g} RK4 steps (T = {T:g} s / dt = {options.dt:g} s) "
                      f"x {per} values"))
        gens = options.n_gen + (options.stage2_n_gen or options.n_gen if options.two_stage else 0)
        rollouts = pop * (gens + 1) * options.n_runs
        works.append((rollouts * steps, f"{pop:.3g} x {gens + 1:.3g} generations x {options.n_runs} runs "
                                        f"x {steps:.3g} RK4 steps"))
    elif solver == "collocation":
        nz = model.nx + model.nu
        for o in (options, *(options.stage(k) for k in range(len(options.warm_up)))):
            pts = o.intervals * (o.degree + 1 + o.check_points)
            parts.append((pts * nz * 4000.0, f"an NLP of {o.intervals} intervals x {o.degree + 1 + o.check_points} "
                                             f"points x {nz} states (about 4 kB each built)"))
    elif solver == "polynomial":
        parts.append((options.n_samples * per * BYTES_PER_VALUE, f"{options.n_samples} torque samples"))
    mem, mem_what = max(parts)
    work, work_what = max(works)
    return Estimate(mem, mem_what, work, work_what)


def check_size(problem, solver: str, options, limits: Limits = Limits()) -> Estimate:
    """:func:`estimate`, raising :class:`RunRefused` when it exceeds ``limits``."""
    est = estimate(problem, solver, options)
    if est.memory > limits.memory_gb * 1e9:
        raise RunRefused(f"{problem.name}: the {solver} run would hold about {_gb(est.memory)} "
                         f"({est.memory_what}); the limit is {_gb(limits.memory_gb * 1e9)} "
                         f"(raise it with --max-memory)")
    if est.work > limits.work:
        raise RunRefused(f"{problem.name}: the {solver} run would take about {est.work:.3g} model steps "
                         f"({est.work_what}); the limit is {limits.work:.3g} (raise it with --max-work)")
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

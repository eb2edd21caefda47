"""Side-by-side comparison of every solver a problem allows: ``python -m sphere_opt compare``.

Runs the polynomial baseline (straight line only), the GA at the paper's budget and at a larger
one, collocation, and the hybrid (collocation warm-started from the best GA result), then writes
``comparison.json``, ``comparison.md`` and overlay figures, each solver's result folder beside,
all in a locked staging folder renamed into place at the end (:mod:`sphere_opt.io.staging`), on
an interrupt too. The table's columns and Markdown are in :mod:`.comparison_table`.
"""

from __future__ import annotations

import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core import interrupts
from ..core.errors import ConfigError, RunRefused, one_line
from ..core.jsondata import strict_json
from ..core.stats import Status
from ..io.config import load_problem
from ..io.guard import Limits, check_output, check_size
from ..io.plots import overlay_figures
from ..io.result import atomic_write, save_result
from ..io.staging import Staging
from ..solvers import options_for, registry, solve
from .comparison_table import (  # the table's names, imported from here too
    COLUMNS,
    PAPER_FIGURES,
    comparison_columns,
    comparison_markdown,
    footnote_marks,
    format_cell,
    paper_figures,
    status_label,
)

if TYPE_CHECKING:
    from ..core.result import Result


@dataclass
class Entry:
    label: str
    result: Result | None
    error: str | None = None
    status: str = "not run"  # of a row without a result: "not run", or "error" (the solver raised)


def phase_times(res) -> dict:
    """The run's time by phase [s], like for like across solvers: ``build_s`` (the NLP builds, or
    the rollout's compile and set-up), ``solve_s`` (IPOPT, or the search) and ``replay_s`` (the
    final CVODES replay), as the solver's ``phase_times`` hook reports them ({} without one)."""
    return registry.get(res.solver).phase_times(res)


def _row(label: str, res, cfg, error: str | None, status: str = "not run") -> dict:
    if res is None:
        return {"solver": label, "success": False, "status": status, "message": error}
    m, r = res.metrics, (res.replay_metrics or res.metrics)
    row = {
        "solver": label,
        "success": bool(res.success),
        "status": str(res.status),
        "objective": m.get("objective"),
        "objective_replayed": r.get("objective"),
        "boundary_error": r.get("boundary_error"),
        "constraint_violation": r.get("constraint_violation"),
        **phase_times(res),
        "wall_time_s": res.stats.wall_time_s,
        "evaluations": res.stats.evaluations,
        "iterations": res.stats.iterations,
        "message": res.message,
        "metrics_replayed": r,
    }
    for metric, _, _ in paper_figures(cfg.paper):
        row[metric] = r.get(metric)
    return row


def solver_plan(problem, large: dict | None = None) -> list[tuple[str, str, dict]]:
    """(label, solver, options changes) of every registered solver that applies to ``problem``,
    each as its ``compare_runs`` hook asks (the GA twice: the paper's budget and ``large``), then
    the hybrid (:data:`~sphere_opt.solvers.registry.HYBRID`) where both its solvers apply."""
    plan: list[tuple[str, str, dict]] = []
    for spec in registry.specs():
        if spec.applies(problem):
            plan += [(label, spec.name, changes) for label, changes in spec.compare_runs(problem, large)]
    label, solver, source = registry.HYBRID
    if any(n == solver for _, n, _ in plan) and any(n == source for _, n, _ in plan):
        plan.append((label, solver, {}))
    return plan


def select(plan: list[tuple[str, str, dict]], solvers) -> list[tuple[str, str, dict]]:
    """The entries of ``plan`` named (by label or solver) in ``solvers`` (None: all); the hybrid
    only by its label; a ConfigError for a name that is neither."""
    if not solvers:
        return plan
    known = list(dict.fromkeys([p[0] for p in plan] + list(registry.names())))
    bad = [s for s in solvers if s not in known]
    if bad:
        raise ConfigError(f"--solvers: unknown solver {bad[0]!r}; choose from {', '.join(known)}")
    return [p for p in plan if p[0] in solvers or (p[1] in solvers and p[0] != registry.HYBRID[0])]


def run_compare(
    problem_path: str | Path,
    out_dir: str | Path,
    solvers: tuple[str, ...] | None = None,
    seed: int | None = None,
    large: dict | None = None,
    progress: bool = False,
    say=None,
    crosscheck: bool = False,
    limits: Limits | None = None,
    force: bool | None = None,
) -> dict:
    """Run every applicable solver on a problem file and write the comparison; returns it, with
    ``comp["folder"]``, where it went. ``say(line)`` (e.g. ``print``) reports each solver as it
    starts and ends. ``crosscheck``: also replay each solver's result in MuJoCo (its figures in its
    folder) and append the cross-check table to comparison.md.

    The folder is made in a locked staging folder beside ``out_dir`` and renamed into place at the
    end (:mod:`sphere_opt.io.staging`): complete or absent; a second compare into the same folder
    while one runs is refused (RunRefused). After a signal (SIGINT, SIGTERM), wherever it lands (a
    solver, its NLP build, its save, the overlays) the solvers after it are not run (rows ``not
    run``), the one under way is its interrupted result, or a row ``interrupted`` when it has none,
    the comparison of the rows is written without the overlay figures, and ``comp["interrupted"]``
    is True.

    Checks before any solve, as ``solve`` makes them: ``limits``, the size guard of every planned
    run (:func:`~sphere_opt.io.guard.check_size`); ``force`` (not None: the command line's), the
    output folder: an existing non-empty one is refused, unless ``force`` and it is a comparison
    folder (it holds comparison.json), which is then deleted whole. RunRefused otherwise. Without
    ``force`` (library use) an earlier comparison in ``out_dir`` is replaced whole at the end; a
    folder that is not empty and no comparison is left alone and the comparison goes to
    ``out_dir-2``."""
    problem, cfg = load_problem(problem_path)
    plan = select(solver_plan(problem, large), solvers)
    say = say or (lambda line: None)
    out = Path(out_dir)
    if limits is not None:
        for _, name, overrides in plan:
            changes = {**overrides, **({"seed": seed} if seed is not None and registry.get(name).seeded else {})}
            check_size(problem, name, options_for(problem, name, changes or None), limits)
    if force is not None:
        _check_compare_out(out, force)
    staging = Staging(out, replace=force is None)
    staging.open()  # refused while another compare writes into ``out``
    run = _Run(problem, cfg, plan, staging, time.perf_counter())
    with interrupts.at_build_exit(run.on_build_exit):
        try:
            _solve_all(run, seed, progress, say)
        except KeyboardInterrupt as exc:  # outside a solver's own handling: that solver's row says so
            interrupts.acknowledge()
            run.stopped = True
            why = interrupts.signal_name() or "SIGINT"
            run.current_failed(f"interrupted ({why}){f': {exc}' if str(exc) not in ('', why) else ''}")
        except BaseException:
            staging.abandon()
            raise
        try:
            comp = run.write(crosscheck)
        except BaseException:  # e.g. a full disk: nothing half-written is left beside ``out``
            staging.abandon()
            raise
    comp["folder"] = str(run.folder)
    return comp


class _Run:
    """One comparison under way: its plan, its finished entries, its staging folder."""

    def __init__(self, problem, cfg, plan, staging: Staging, t0: float):
        self.problem, self.cfg, self.plan, self.staging, self.t0 = problem, cfg, plan, staging, t0
        self.entries: list[Entry] = []
        self.stopped = False
        self.current: str | None = None  # the label being solved or saved
        self.folder: Path = staging.out

    def current_failed(self, why: str) -> None:
        """The solver under way has no result: its row says ``why``; the rest are not run."""
        done = {e.label for e in self.entries}
        for label, _, _ in self.plan:
            if label == self.current and label not in done:
                self.entries.append(Entry(label, None, why, "interrupted"))
            elif label not in done:
                self.entries.append(Entry(label, None, "not run: the comparison was interrupted"))
        self.entries.sort(key=lambda e: [p[0] for p in self.plan].index(e.label))

    def comparison(self) -> dict:
        rows = [_row(e.label, e.result, self.cfg, e.error, e.status) for e in self.entries]
        _gaps(rows, self.entries)
        comp: dict[str, Any] = {
            "problem": self.problem.name,
            "model": self.problem.model.name,
            "paper": self.cfg.paper,
            "choices": list(self.cfg.choices),
            "rows": rows,
            "interrupted": self.stopped,
            "wall_time_s": time.perf_counter() - self.t0,
        }
        from ..core.provenance import provenance

        comp.update(provenance())  # commit and versions
        return comp

    def on_build_exit(self) -> str:
        """The watchdog's hook (a signal during an NLP build ends the process): the comparison of
        the rows finished, renamed into place."""
        self.stopped = True
        self.current_failed("interrupted while building its NLP")
        comp = self.comparison()
        work = self.staging.path
        atomic_write(work / "comparison.json", strict_json(comp, indent=2))
        atomic_write(work / "comparison.md", comparison_markdown(comp))
        return f"the comparison of the solvers finished is in {self.staging.finish()}/"

    def write(self, crosscheck: bool) -> dict:
        """comparison.json and .md (the cross-check, the overlays unless interrupted) in the staging
        folder, then renamed into place; an interrupt during the overlays drops them, the comparison
        is kept and marked interrupted."""
        work = self.staging.path
        with interrupts.phase("defer"):
            comp = self.comparison()
            atomic_write(work / "comparison.json", strict_json(comp, indent=2))
            report = comparison_markdown(comp)
            atomic_write(work / "comparison.md", report)
        if not self.stopped:
            try:
                if crosscheck:
                    from .crosscheck.command import crosscheck_folder, markdown_section

                    done = [e for e in self.entries if e.result is not None]
                    comp["crosscheck"] = {e.label: crosscheck_folder(work / e.label) for e in done}
                    report += markdown_section(comp["crosscheck"])
                overlay_figures([e for e in self.entries if e.result is not None], work)
                with interrupts.phase("defer"):
                    atomic_write(work / "comparison.json", strict_json(comp, indent=2))
                    atomic_write(work / "comparison.md", report)
            except KeyboardInterrupt:
                with interrupts.phase("defer"):
                    interrupts.acknowledge()
                    self.stopped = comp["interrupted"] = True
                    comp.pop("crosscheck", None)
                    for p in work.glob("overlay_*"):
                        p.unlink()
                    for e in self.entries:  # the cross-check's files in the solvers' folders
                        for p in (work / e.label).glob("crosscheck*"):
                            p.unlink() if p.is_file() else shutil.rmtree(p, ignore_errors=True)
                    atomic_write(work / "comparison.json", strict_json(comp, indent=2))
                    atomic_write(work / "comparison.md", comparison_markdown(comp))
        self.folder = self.staging.finish()
        return comp


def _solve_all(run: _Run, seed, progress: bool, say) -> None:
    """Solve every planned run into the staging folder, in order (see :func:`run_compare`)."""
    plan, entries, work = run.plan, run.entries, run.staging.path
    hybrid, _, source = registry.HYBRID
    best_source = None
    for k, (label, name, overrides) in enumerate(plan):
        run.current = label
        if run.stopped:
            entries.append(Entry(label, None, "not run: the comparison was interrupted"))
            continue
        changes = {**overrides, **({"seed": seed} if seed is not None and registry.get(name).seeded else {})}
        guess = None
        if label == hybrid:
            if best_source is None:
                entries.append(Entry(label, None, f"no {source} result to warm-start from"))
                say(f"[{k + 1}/{len(plan)}] {label}: skipped, no {source} result to warm-start from")
                continue
            guess = best_source
        say(
            f"[{k + 1}/{len(plan)}] {label}: solving with {name}"
            f"{f' from the best {source} result' if guess else ''} ..."
        )
        try:
            with interrupts.phase("solve"):  # as the solve command's (the signal tests aim at it)
                res = solve(run.problem, name, changes or None, guess=guess, progress=progress)
        except (ValueError, RuntimeError) as exc:
            entries.append(Entry(label, None, one_line(exc), "error"))
            say(f"[{k + 1}/{len(plan)}] {label}: error: {entries[-1].error}")
            continue
        run.stopped = res.status == "interrupted" or interrupts.requested()
        try:
            save_result(res, work / label, figures=not run.stopped)
        except KeyboardInterrupt:  # the result is whole in memory, its folder was not written
            interrupts.acknowledge()
            run.stopped = True
            if res.status != "interrupted":
                res.status = Status.INTERRUPTED
                res.message = f"interrupted while saving its folder (not written): {res.message}"
        entries.append(Entry(label, res))
        say(
            f"[{k + 1}/{len(plan)}] {label}: {'ok' if res.success else res.status.value}, objective "
            f"{format_cell((res.replay_metrics or res.metrics).get('objective'))}, {res.stats.wall_time_s:.1f} s"
        )
        if name == source:
            score = res.replay_metrics or res.metrics
            if best_source is None or _better(score, best_source.replay_metrics or best_source.metrics):
                best_source = res
    run.current = None


def _check_compare_out(out: Path, force: bool) -> None:
    """Refuse an unusable output folder before solving (solve's rules, :func:`check_output`, for a
    comparison folder: one holding comparison.json); with ``force`` an earlier comparison there is
    deleted whole, so that no row of it survives into this one."""
    if out.is_dir() and any(out.iterdir()):
        if not force:
            raise RunRefused(f"--out {out}: exists and is not empty; use --force to replace it whole")
        if not (out / "comparison.json").exists():
            raise RunRefused(f"--out {out}: not a comparison folder (no comparison.json); --force replaces only those")
        if Path.cwd().resolve().is_relative_to(out.resolve()):
            raise RunRefused(f"--out {out}: holds the current folder; --force would delete it")
        check_output(out.parent / f".{out.name}.check", False)  # the parent writable
        shutil.rmtree(out)
        return
    check_output(out, False)


def evaluations_to_within(history: dict | None, target: float, frac: float) -> int | None:
    """Evaluations spent (counted across the GA's runs, in order) until a run's best feasible
    objective first came within ``frac`` of ``target``; None if it never did, or if the history
    keeps no per-generation best of that objective (the two-stage GA: stage 1 records the path
    error, stage 2 a Pareto set)."""
    if not history or target is None:
        return None
    runs = history.get("runs", [history])
    if not all("best" in run for run in runs):
        return None
    for run in runs:
        for best, cv, n in zip(run["best"], run.get("best_cv", [0.0] * len(run["best"])), run["n_evals"]):
            if cv <= 0 and best <= target + frac * abs(target):
                return int(n)
    return None


def _gaps(rows: list[dict], entries: list[Entry]) -> None:
    """Add gap_pct, the time ratios (``time_ratio`` of the wall times, and ``build_ratio``,
    ``solve_ratio``, ``replay_ratio`` phase by phase, :func:`phase_times`) and the evaluations to
    within 1 % / 5 % of the reference's optimum to the rows of the feasible results of the
    solver compared (:data:`~sphere_opt.solvers.registry.GAP`: the GA against collocation)."""
    compared, reference = registry.GAP
    col = next((r for r in rows if r["solver"] == reference and r.get("success")), None)
    if col is None or col.get("objective_replayed") is None:
        return
    J = col["objective_replayed"]

    def ratio(a, b):
        return a / b if a is not None and b else None

    for r, e in zip(rows, entries):
        if (
            e.result is None
            or e.result.solver != compared
            or not r.get("success")
            or r.get("objective_replayed") is None
        ):
            continue  # an infeasible result has no gap to speak of
        r["gap_pct"] = 100 * (r["objective_replayed"] - J) / abs(J) if J else None
        r["time_ratio"] = ratio(r["wall_time_s"], col["wall_time_s"])
        for phase in ("build", "solve", "replay"):
            r[f"{phase}_ratio"] = ratio(r.get(f"{phase}_s"), col.get(f"{phase}_s"))
        r["evals_to_1pct"] = evaluations_to_within(e.result.history, J, 0.01)
        r["evals_to_5pct"] = evaluations_to_within(e.result.history, J, 0.05)


def _better(a: dict, b: dict) -> bool:
    fa, fb = (a.get("constraint_violation") or 0) <= 1e-6, (b.get("constraint_violation") or 0) <= 1e-6
    if fa != fb:
        return fa
    return (a.get("objective") or np.inf) < (b.get("objective") or np.inf)


__all__ = [
    "COLUMNS",
    "PAPER_FIGURES",
    "Entry",
    "comparison_columns",
    "comparison_markdown",
    "evaluations_to_within",
    "footnote_marks",
    "format_cell",
    "paper_figures",
    "phase_times",
    "run_compare",
    "select",
    "solver_plan",
    "status_label",
]

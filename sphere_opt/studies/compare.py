"""Side-by-side comparison of every solver a problem allows: ``python -m sphere_opt compare``.

Runs the polynomial baseline (straight line only), the GA at the paper's budget and at a larger
one, collocation, and the hybrid (collocation warm-started from the best GA result), then writes
``comparison.json``, ``comparison.md`` and overlay figures, each solver's result folder beside.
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
from ..core.stats import IPOPT_CONVERGED
from ..io.config import load_problem
from ..io.guard import Limits, check_output, check_size
from ..io.plots import overlay_figures
from ..io.result import atomic_write, save_result
from ..solvers import options_for, registry, solve

if TYPE_CHECKING:
    from ..core.result import Result


COLUMNS = (
    "solver",
    "status",
    "objective",
    "objective_replayed",
    "boundary_error",
    "constraint_violation",
    "build_s",
    "solve_s",
    "replay_s",
    "wall_time_s",
    "evaluations",
    "message",
)
# the paper's figures, by the key of a problem file's ``paper:`` section: (our metric of the
# same quantity, its unit); compare sets the paper's figure beside our replayed metric
PAPER_FIGURES = {
    "peak_power_ga": ("peak_power", "W"),
    "final_time_ga": ("final_time", "s"),
    "max_path_error_pct": ("max_path_error_pct", "%"),
    "peak_power1_after": ("peak_power1", "W"),
    "peak_power2_after": ("peak_power2", "W"),
}


@dataclass
class Entry:
    label: str
    result: Result | None
    error: str | None = None
    status: str = "not run"  # of a row without a result: "not run", or "error" (the solver raised)


def paper_figures(paper: dict) -> list[tuple[str, str, float]]:
    """(our metric, unit, the paper's figure) for every figure of a ``paper:`` section that has
    a metric of the same quantity (:data:`PAPER_FIGURES`)."""
    return [(*PAPER_FIGURES[k], float(v)) for k, v in paper.items() if k in PAPER_FIGURES]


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
    """Run every applicable solver on a problem file and write the comparison; returns it.
    ``say(line)`` (e.g. ``print``) reports each solver as it starts and ends. ``crosscheck``: also replay each
    solver's result in MuJoCo (its figures in its folder) and append the cross-check table to
    comparison.md. After a Ctrl-C (a solver's result ``interrupted``) the solvers after it are
    not run (rows ``not run``), the comparison of those run is written without the overlay
    figures, and ``comp["interrupted"]`` is True.

    Checks before any solve, as ``solve`` makes them: ``limits``, the size guard of every planned
    run (:func:`~sphere_opt.io.guard.check_size`); ``force`` (not None: the command line's), the
    output folder: an existing non-empty one is refused, unless ``force`` and it is a comparison
    folder (it holds comparison.json), which is then replaced whole. RunRefused otherwise."""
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
    out.mkdir(parents=True, exist_ok=True)
    entries: list[Entry] = []
    hybrid, _, source = registry.HYBRID
    best_source, stopped = None, False
    t0 = time.perf_counter()
    for k, (label, name, overrides) in enumerate(plan):
        if stopped:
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
            res = solve(problem, name, changes or None, guess=guess, progress=progress)
        except (ValueError, RuntimeError) as exc:
            entries.append(Entry(label, None, one_line(exc), "error"))
            say(f"[{k + 1}/{len(plan)}] {label}: error: {entries[-1].error}")
            continue
        stopped = res.status == "interrupted" or interrupts.requested()
        save_result(res, out / label, figures=not stopped)
        entries.append(Entry(label, res))
        say(
            f"[{k + 1}/{len(plan)}] {label}: {'ok' if res.success else res.status.value}, objective "
            f"{format_cell((res.replay_metrics or res.metrics).get('objective'))}, {res.stats.wall_time_s:.1f} s"
        )
        if name == source:
            score = res.replay_metrics or res.metrics
            if best_source is None or _better(score, best_source.replay_metrics or best_source.metrics):
                best_source = res
    rows = [_row(e.label, e.result, cfg, e.error, e.status) for e in entries]
    _gaps(rows, entries)
    comp: dict[str, Any] = {
        "problem": problem.name,
        "model": problem.model.name,
        "paper": cfg.paper,
        "choices": list(cfg.choices),
        "rows": rows,
        "interrupted": stopped,
        "wall_time_s": time.perf_counter() - t0,
    }
    from ..core.provenance import provenance

    comp.update(provenance())  # commit and versions
    atomic_write(out / "comparison.json", strict_json(comp, indent=2))
    report = comparison_markdown(comp)
    if crosscheck and not stopped:
        from .crosscheck.command import crosscheck_folder, markdown_section

        comp["crosscheck"] = {e.label: crosscheck_folder(out / e.label) for e in entries if e.result is not None}
        report += markdown_section(comp["crosscheck"])
        atomic_write(out / "comparison.json", strict_json(comp, indent=2))
    atomic_write(out / "comparison.md", report)
    if not stopped:
        overlay_figures([e for e in entries if e.result is not None], out)
    return comp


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


def format_cell(v, flag: str = "") -> str:
    """A table cell: 4 significant digits, yes/no, or a dash for None; a number of a flagged
    run carries the run's footnote mark ``flag`` (e.g. ``†1``) in its own cell."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}" + (f" {flag}" if flag else "")
    if isinstance(v, int):
        return str(v) + (f" {flag}" if flag else "")
    return str(v)


def status_label(row: dict) -> str:
    """``ok`` for a run that succeeded, else its status; a solver status that reads like success
    (IPOPT's ``Solve_Succeeded`` on a run whose replay disagrees) becomes ``flagged``."""
    if row.get("success"):
        return "ok"
    status = row.get("status") or "flagged"
    return "flagged" if status in {"ok", "success", *IPOPT_CONVERGED} else status


def footnote_marks(rows: list[dict], start: int = 1) -> dict[str, str]:
    """A footnote mark per flagged (or not run) row, by solver label: ``†1``, ``†2``, ..."""
    flagged = [r["solver"] for r in rows if not r.get("success")]
    return {label: f"†{k}" for k, label in enumerate(flagged, start)}


def comparison_columns(comp: dict) -> list[str]:
    """:data:`COLUMNS`, with one column per paper figure after the objectives."""
    figs = [f"{metric} [{unit}] (paper {v:g})" for metric, unit, v in paper_figures(comp["paper"])]
    return list(COLUMNS[:4]) + figs + list(COLUMNS[4:])


def comparison_markdown(comp: dict) -> str:
    """A Markdown table of a comparison, one row per solver, every column of
    :func:`comparison_columns`; every number of a flagged run is marked, with a footnote that
    gives the reason."""
    cols = comparison_columns(comp)
    keys = list(COLUMNS[:4]) + [m for m, _, _ in paper_figures(comp["paper"])] + list(COLUMNS[4:])
    marks = footnote_marks(comp["rows"])
    lines = [f"# {comp['problem']} ({comp['model']})", "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in comp["rows"]:
        flag = marks.get(r["solver"], "")
        cells = [
            format_cell(r.get(k), flag) if k != "status" else status_label(r) + (f" {flag}" if flag else "")
            for k in keys
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [""] + [
        f"{mark} {label}: not a result, {next(r for r in comp['rows'] if r['solver'] == label)['message']}"
        for label, mark in marks.items()
    ]
    lines += [
        "",
        "Measured on the replay: the solver's controls integrated open loop by CVODES. Times: build_s is "
        "collocation's NLP build or the GA's compile and set-up, solve_s IPOPT or the GA's search, replay_s the "
        "final CVODES replay.",
        f"Paper: {comp['paper']}",
        "",
        "Choices:",
    ] + [f"- {c}" for c in comp["choices"]]
    return "\n".join(lines) + "\n"

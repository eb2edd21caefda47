"""Regenerate the results table (README and docs), the problem catalogue and the benchmark pages.

    python benchmarks/paper_tables.py            # run every paper problem, rewrite the pages
    python benchmarks/paper_tables.py --catalogue-only   # no solves: rewrite the pages from benchmarks/results/*.json
    python benchmarks/paper_tables.py --only paper_fig4_forward   # the directly run figures only
    python benchmarks/paper_tables.py --readme /tmp/README.md --docs /tmp/docs   # write the sections elsewhere
    python benchmarks/paper_tables.py --check    # re-run the fast rows; exit 1 if they differ from the file

Each paper experiment is run through ``sphere_opt.studies.compare.run_compare`` (polynomial, GA at the
paper's budget and a larger one, collocation, hybrid) into ``out/paper_tables/<problem>/``;
the raw numbers go to ``benchmarks/results/paper_tables.json`` with the seed, the git commit,
the package versions and the wall times (each problem's own, and a total recomputed from them,
so that an ``--only`` rerun replaces its parts and keeps the others'), and the sections between
the ``<!-- name:start -->`` markers are rewritten: ``results`` in the README and in
``docs/results.md``, ``catalogue`` in ``docs/reference/catalogue.md``, ``benchmarks`` in
``docs/benchmarks.md`` (:data:`DOCS_PAGES`).
In the tables every number of a flagged run (infeasible, or a replay that disagrees with the
solver) carries a dagger and a footnote with the reason: it is not a result.

``--check`` re-runs the fast rows (:data:`CHECK_PROBLEMS` with :data:`CHECK_SOLVERS`, and the
directly run figures) and compares them with the results file (:func:`check_results`): it
rewrites nothing, and exits 1 naming every row and number that differs beyond its tolerance.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

import summaries

from sphere_opt.core.metrics import timed_lag_floor
from sphere_opt.core.provenance import provenance
from sphere_opt.io.catalogue import catalogue
from sphere_opt.io.config import load_problem, variant_base
from sphere_opt.io.result import atomic_write
from sphere_opt.studies.compare import format_cell, run_compare, solver_plan, status_label

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
RESULTS = ROOT / "benchmarks" / "results"

SLEW = "adds a torque slew limit of 10 N m/s (without one the least peak power has no minimiser)"
# (row label, problem file, metric reported, paper value key, paper-faithful GA problem file,
#  how the row's definition departs from the paper's; the file's other choices are in the catalogue)
ROWS = [
    ("Table 2: peak power, straight line [W]", "straight_power", "peak_power", "peak_power_ga", "straight_power", SLEW),
    (
        "Table 2 on the exact planar model [W]",
        "straight_power_exact",
        "peak_power",
        "peak_power_ga",
        "straight_power_exact",
        "the exact planar model, not the paper's small-angle one; " + SLEW,
    ),
    (
        "Table 3: least time, straight line [s]",
        "straight_time",
        "final_time",
        "final_time_ga",
        "straight_time",
        "peak power capped at 6.604 W, the paper's polynomial peak (the paper states no cap); " + SLEW,
    ),
    (
        "Table 3 on the exact planar model [s]",
        "straight_time_exact",
        "final_time",
        "final_time_ga",
        "straight_time_exact",
        "the exact planar model; the cap and slew limit of Table 3",
    ),
    (
        "Figs 13-15: circle 3.5 m, largest radial error [% of r]",
        "circle_3p5",
        "max_path_error_pct",
        "max_path_error_pct",
        "circle_3p5_paper",
        "no timing law: once around in 30 s, the speed along the circle free (the paper does not say "
        "how it timed the path); the torques within +-6 N m (the paper's [0, 6] in the paper-faithful column, on the circle "
        "travelled clockwise: see circle_3p5_paper)",
    ),
    (
        "Circle 3.5 m timed: largest distance to a reference point moving uniformly [% of r]",
        "circle_3p5_timed",
        "max_path_error_pct",
        None,
        None,
        "TIMED",
    ),
    (
        "Figs 16-17: off-path circle 4.5 m, time to join [s]",
        "circle_4p5_offpath",
        "join_time",
        None,
        "circle_4p5_offpath_paper",
        "joined: the first time after which the radial error stays within 0.05 m to the end; never: the error is above "
        "0.05 m at t = 30 s. The paper-faithful column goes clockwise (circle_4p5_offpath_paper)",
    ),
    (
        "Figs 16-17: off-path circle 4.5 m, max error after joining [m]",
        "circle_4p5_offpath",
        "max_path_error_after_join",
        None,
        "circle_4p5_offpath_paper",
        "within 0.05 m by the definition of joining",
    ),
    (
        "Table 4: circle 4.5 m, peak power motor 1 [W]",
        "circle_4p5_power",
        "peak_power1",
        "peak_power1_after",
        "circle_4p5_power_paper",
        "one objective, eq 40's peak of |P1| + |P2| (the paper's stage 2 is multi-objective); the 0.05 m tolerance from "
        "t = 10 s, not at every point (the robot starts 1.67 m off the circle); the slew limit. Paper: after its stage 2. "
        "The paper-faithful column goes clockwise (circle_4p5_power_paper)",
    ),
    (
        "Table 4: circle 4.5 m, peak power motor 2 [W]",
        "circle_4p5_power",
        "peak_power2",
        "peak_power2_after",
        "circle_4p5_power_paper",
        "as the row above",
    ),
]


def timed_floor_text(name: str) -> str:
    """The departs-column text of the timed circle: its floor from the acceleration limit,
    computed from the model and the torque bound (:func:`sphere_opt.core.metrics.timed_lag_floor`)."""
    problem, _ = load_problem(PROBLEMS / f"{name}.yaml")
    f = timed_lag_floor(problem)
    lo, hi = problem.bounds.tau
    return (
        f"not the paper's measure (circle_3p5 is): from rest the robot trails the reference, which leaves at "
        f"{format_cell(f['reference_speed'])} m/s. Floor from the acceleration limit: **{format_cell(f['lag_pct'])} %** "
        f"({format_cell(f['lag'])} m at t = {format_cell(f['at_time'])} s; steady acceleration at most "
        f"{format_cell(f['accel_limit'])} m/s^2 under {lo:g} <= tau <= {hi:g} N m, computed from the model; a floor as far as the "
        f"pendulum's swing adds nothing to the steady acceleration)"
    )


def direct_runs() -> dict:
    """The paper's figures that no optimiser produces, run directly: Fig. 4 (forward dynamics)
    and Figs 6-7 (the polynomial baseline replayed on the exact planar and the full model)."""
    from sphere_opt.io.config import solver_options
    from sphere_opt.solvers import solve

    out = {}
    for name, solver in (("paper_fig4_forward", "simulate"), ("straight_power", "polynomial")):
        problem, cfg = load_problem(PROBLEMS / f"{name}.yaml")
        _, opts = solver_options(cfg, solver)
        t0 = time.perf_counter()
        res = solve(problem, solver, opts)
        rec = {
            "success": res.success,
            "message": res.message,
            "wall_time_s": time.perf_counter() - t0,
            "metrics": res.metrics,
            "metrics_replayed": res.replay_metrics,
            "paper": dict(cfg.paper),
        }
        if "replays" in res.extra:
            rec["replays"] = {
                k: {kk: v for kk, v in r.items() if not isinstance(v, list)} for k, r in res.extra["replays"].items()
            }
        out[f"{name}:{solver}"] = rec
    return out


def direct_table(direct: dict, notes: Footnotes) -> list[str]:
    fwd, poly = direct.get("paper_fig4_forward:simulate"), direct.get("straight_power:polynomial")
    lines = [
        "### The paper's figures run directly",
        "",
        "| experiment | paper | ours | definition |",
        "|---|---|---|---|",
    ]
    if fwd:
        f = notes.mark("paper_fig4_forward", {"solver": "simulate", **fwd})
        x, y = fwd["metrics"]["final_position"]
        lines.append(
            f"| Fig. 4: forward, 2 N·m on each motor for 20 s from rest: final position (x, y) [m] | plotted only | "
            f"({format_cell(float(x))}, {format_cell(float(y))}){f' {f}' if f else ''} | as the paper (`paper_fig4_forward`) |"
        )
    if poly:
        f = notes.mark("straight_power", {"solver": "polynomial", **poly})
        ex, full = poly["replays"]["planar_exact"], poly["replays"]["full_3d"]
        lines += [
            f"| Figs 6-7: polynomial peak power as planned (small-angle model) [W] | {format_cell(poly['paper'].get('peak_power_polynomial'))} "
            f"| {format_cell(poly['metrics']['peak_power'], f)} | quintic X(t), quasi-static inversion (`straight_power`, solver polynomial) |",
            f"| Figs 6-7: polynomial peak power replayed, small-angle / exact planar model [W] | — | "
            f"{format_cell(poly['metrics_replayed']['peak_power'], f)} / {format_cell(ex['peak_power1'], f)} | the planned torque, open loop |",
            f"| Fig. 7: speed reached at T = 7 s, exact planar / full model (desired {format_cell(ex['desired_v'])}) [m/s] | — | "
            f"{format_cell(ex['final_v'], f)} / {format_cell(full['final_v'], f)} | the planned torque, open loop; tau2 = 0 on the full model |",
        ]
    return lines + [""]


# the docs pages (relative to the docs folder) whose marked sections this script writes
DOCS_PAGES = {"results": "results.md", "catalogue": "reference/catalogue.md", "benchmarks": "benchmarks.md"}


def new_tasks_section(d: dict) -> str:
    """The README's lines on a user's own problems (``benchmarks/new_tasks.py``), then the headlines of the
    closed-loop tracking and fatrop results files where they exist."""
    s = summaries.new_tasks(d)
    text = (
        "### A user's own problems, first try\n\n"
        f"`python benchmarks/new_tasks.py` (seed {d.get('seed')}, commit and load in `benchmarks/results/new_tasks.json`): "
        f"seeded tasks no problem file resembles, each solved with the defaults only: {s['first try']}.\n"
    )
    path = RESULTS / "tracking.json"
    lines = summaries.tracking(json.loads(path.read_text())) if path.exists() else None
    if lines:
        text += (
            "\n### Closed-loop tracking\n\n`python benchmarks/tracking.py` (`benchmarks/results/tracking.json`):\n\n"
        )
        text += "".join(f"- {k}: {v}\n" for k, v in lines.items())
    path = RESULTS / "fatrop.json"
    if path.exists():
        ratios = summaries.fatrop_ratios(json.loads(path.read_text()))
        if ratios:
            text += (
                "\n### fatrop beside IPOPT\n\n`python benchmarks/fatrop.py` (`benchmarks/results/fatrop.json`): "
                "fatrop's re-solve time over IPOPT's on the same stage-ordered NLP, "
                + ", ".join(f"{k} {v:.2f}" for k, v in ratios.items())
                + "; `collocation.nlpsol: auto` takes fatrop on the planar models only (the [benchmarks page]"
                "(docs/benchmarks.md) says why).\n"
            )
    return text


def replace_section(text: str, name: str, body: str, where: str = "README.md") -> str:
    pat = re.compile(rf"(<!-- {name}:start -->\n).*?(<!-- {name}:end -->)", re.S)
    if not pat.search(text):
        raise SystemExit(f"{where} has no <!-- {name}:start/end --> markers")
    return pat.sub(lambda m: m.group(1) + body.rstrip() + "\n" + m.group(2), text)


NEVER = ("join_time", "max_path_error_after_join")  # metrics that are inf (null in JSON) when never joined


class Footnotes:
    """Dagger marks for the numbers of flagged runs, one per (problem, solver), with the reason."""

    def __init__(self):
        self.marks: dict[tuple[str, str], str] = {}
        self.reasons: list[str] = []

    def mark(self, problem: str, row: dict | None) -> str:
        if not row or row.get("success"):
            return ""
        key = (problem, row["solver"])
        if key not in self.marks:
            self.marks[key] = f"†{len(self.marks) + 1}"
            self.reasons.append(
                f"{self.marks[key]} `{problem}`, {row['solver']}: {status_label(row)}: "
                f"{row.get('message') or 'no message'}"
            )
        return self.marks[key]

    def cell(self, problem: str, row: dict | None, key: str) -> str:
        v = _get(row, key)
        if v is None and key in NEVER and key in ((row or {}).get("metrics_replayed") or {}):
            return f"never {self.mark(problem, row)}".strip()  # inf in the file: never stays within the tolerance
        return format_cell(v, self.mark(problem, row) if v is not None else "")

    def lines(self) -> list[str]:
        return (
            ["Not results (each a flagged run: the number is what it reached, not a solution):", ""]
            + [f"- {r.replace('|', chr(92) + '|')}" for r in self.reasons]
            + [""]
            if self.reasons
            else []
        )


# The reconfiguration problems (issue 32): rest to rest to a position and a shell attitude; every
# solver that applies, the triangle baseline (Bai, Svinin and Yamamoto 2018) among them.
ATTITUDE_PROBLEMS = ("reorient_z90", "reconfigure", "reorient_z90_time")
ATTITUDE_COLUMNS = (
    ("effort", "effort ∫τ² dt [N² m² s]"),
    ("final_time", "time [s]"),
    ("attitude_error", "attitude error [rad]"),
    ("position_error", "position error [m]"),
)


def attitude_table(runs: dict, notes: Footnotes) -> list[str]:
    """One row per solver run of each reconfiguration problem: effort, time, attitude and
    position error on the CVODES replay; a flagged run's numbers marked (footnotes). Nothing
    when no reconfiguration problem was run."""
    if not any(name in runs for name in ATTITUDE_PROBLEMS):
        return []
    lines = [
        "### Reconfiguration: position and shell attitude",
        "",
        "Rest to rest to a position and an attitude of the shell (`attitude: terminal` in the problem file; "
        "the error is the geodesic angle). The triangle baseline rolls three straight legs along geodesics "
        "(each planned by collocation on its line); collocation, shooting and the GA solve the whole problem.",
        "",
        "| problem | method | " + " | ".join(h for _, h in ATTITUDE_COLUMNS) + " | status |",
        "|---|---|" + "---|" * (len(ATTITUDE_COLUMNS) + 1),
    ]
    for name in ATTITUDE_PROBLEMS:
        comp = runs.get(name)
        if comp is None:
            continue
        for row in comp["rows"]:
            cells = [notes.cell(name, row, key) for key, _ in ATTITUDE_COLUMNS]
            lines.append(f"| `{name}` | {row['solver']} | " + " | ".join(cells) + f" | {status_label(row)} |")
    return lines + [""]


def _get(row: dict | None, key: str):
    if not row:
        return None
    return (row.get("metrics_replayed") or {}).get(key)


def run_all(out: Path, seed: int, only: list[str] | None = None) -> dict:
    """Every paper problem through compare (a variant: the paper-faithful GA only), and the
    directly run figures; each with its own wall time."""
    runs: dict[str, dict] = {}
    times: dict[str, float] = {}
    needed = sorted(
        {r[1] for r in ROWS} | {r[4] for r in ROWS if r[4]} | {"paper_fig4_forward"} | set(ATTITUDE_PROBLEMS)
    )
    if only:
        needed = [n for n in needed if n in only]
    out_direct = {}
    if "paper_fig4_forward" in needed:
        t0 = time.perf_counter()
        out_direct = {"direct": direct_runs()}
        times["direct"] = time.perf_counter() - t0
    for name in (n for n in needed if n != "paper_fig4_forward"):
        path = PROBLEMS / f"{name}.yaml"
        if not path.exists():
            print(f"skip {name}: no problem file")
            continue
        own = name in ATTITUDE_PROBLEMS  # rows of their own, every solver (a variant of reorient_z90 too)
        solvers = ("ga_paper",) if variant_base(path) is not None and not own else None
        problem, cfg = load_problem(path)
        if solvers is None and not own and len(problem.model.ground) == 2 and cfg.shooting is None:
            # shooting over the spline on a 30 s full-model path runs where the file says how
            # (its shooting section: circle_3p5); from the defaults' starts over the whole torque
            # box no start converged in 12 min (benchmarks/results/spline_ceiling.json)
            solvers = tuple(label for label, _, _ in solver_plan(problem) if label != "shooting")
        t0 = time.perf_counter()
        print(f"== {name}", flush=True)
        runs[name] = run_compare(path, out / name, solvers=solvers, seed=seed)
        times[name] = time.perf_counter() - t0
        print(f"   {times[name]:.1f} s", flush=True)
    return {"runs": runs, "run_wall_time_s": times, **out_direct}


# the table's solver columns: (column, which run: the row's problem or its paper-faithful variant, solver label)
SOLVER_COLUMNS = {
    "polynomial": ("problem", "polynomial"),
    "GA (paper-faithful)": ("faithful", "ga_paper"),
    "GA (ours, larger)": ("problem", "ga_large"),
    "spline + gradient (shooting)": ("problem", "shooting"),
    "collocation": ("problem", "collocation"),
    "hybrid": ("problem", "hybrid"),
}


def row_cells(runs: dict, name: str, faithful: str | None) -> list[dict]:
    """The solver cells of one results row: {column, problem, row (the comparison row)}."""
    out = []
    for column, (which, solver) in SOLVER_COLUMNS.items():
        problem = name if which == "problem" else faithful
        comp = runs.get(problem) if problem else None
        row = next((r for r in comp["rows"] if r["solver"] == solver), None) if comp else None
        if row is not None:
            out.append({"column": column, "problem": problem, "row": row})
    return out


def headline_numbers(runs: dict) -> list[dict]:
    """Every solver cell of the results table as a record (for the golden file the regression
    test pins): row label, column, problem, solver, metric, value, success."""
    out = []
    for label, name, key, _, faithful, _ in ROWS:
        if name in runs:
            out += [
                {
                    "row": label,
                    "column": c["column"],
                    "problem": c["problem"],
                    "solver": c["row"]["solver"],
                    "metric": key,
                    "value": _get(c["row"], key),
                    "success": bool(c["row"].get("success")),
                }
                for c in row_cells(runs, name, faithful)
            ]
    return out


def results_table(runs: dict, direct: dict | None = None) -> str:
    notes = Footnotes()
    head = ["experiment", "paper", *SOLVER_COLUMNS, "departs from the paper (every file's choices: catalogue)"]
    lines = [
        "## Results: paper vs GA vs collocation",
        "",
        "Regenerate with `python benchmarks/paper_tables.py` (seed, commit, versions and wall times in "
        "`benchmarks/results/paper_tables.json`). Every number is measured on the CVODES replay "
        "of the solver's torques, not on the solver's own grid. A number marked † is not a result: its run "
        "ended flagged (infeasible, or a replay that disagrees with the solver); the footnotes give the reason.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for label, name, key, paper_key, faithful, departs in ROWS:
        comp = runs.get(name)
        if comp is None:
            continue
        paper = comp["paper"].get(paper_key) if paper_key else None
        if departs == "TIMED":
            departs = timed_floor_text(name)
        cells = {c["column"]: notes.cell(c["problem"], c["row"], key) for c in row_cells(runs, name, faithful)}
        lines.append(
            "| "
            + " | ".join(
                [label, format_cell(paper)]
                + [cells.get(col, "—") for col in SOLVER_COLUMNS]
                + [(f"`{name}`" + (f": {departs}" if departs else ": no")).replace("|", "\\|")]
            )
            + " |"
        )
    lines += [
        "",
        "A dash: not applicable, or no replay. Never: the motion does not stay within the tolerance up to the "
        "end. Each run's status is also in "
        "`out/paper_tables/<problem>/comparison.md`."
        + "".join(
            f" On `{n}` every run is flagged."
            for n, comp in runs.items()
            if comp["rows"] and not any(r.get("success") for r in comp["rows"])
        ),
        "",
    ]
    lines += friction_table(runs, notes)
    lines += attitude_table(runs, notes)
    lines += direct_table(direct or {}, notes)
    lines += notes.lines()
    lines += [
        "### GA against collocation",
        "",
        "Objective gap of the GA's replayed optimum over collocation's (%); time ratios GA / collocation, "
        "like for like: the whole run (wall), the set-up (the GA's rollout compile or its load from the disk "
        "cache, against collocation's NLP build), the search (the GA's generations against IPOPT, warm-up "
        "stages included) and the final CVODES replay; and the evaluations the GA needed to come within 1 % and "
        "5 % of the collocation optimum (— : never, within its budget). Infeasible GA results are left out. "
        "Ratios measured in one run on a shared 2-core machine.",
        "",
        "| problem | GA budget | gap [%] | wall ratio | set-up ratio | search ratio | replay ratio | evals to 5 % | evals to 1 % |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, comp in runs.items():
        for r in comp["rows"]:
            if r["solver"].startswith("ga") and "gap_pct" in r and r.get("success"):
                lines.append(
                    f"| {name} | {r['solver']} | {format_cell(r['gap_pct'])} | {format_cell(r['time_ratio'])} | "
                    f"{format_cell(r.get('build_ratio'))} | {format_cell(r.get('solve_ratio'))} | "
                    f"{format_cell(r.get('replay_ratio'))} | {format_cell(r['evals_to_5pct'])} | "
                    f"{format_cell(r['evals_to_1pct'])} |"
                )
    lines.append("")
    return "\n".join(lines)


def friction_table(runs: dict, notes: Footnotes) -> list[str]:
    """The friction coefficient each result of the table needs, mu_req = max |F_t| / N over its
    CVODES replay (the ground must supply at least this for rolling without slip)."""
    lines = [
        "### Friction each result needs",
        "",
        "μ_req = max |F_t| / N over the replayed motion, from the model's contact force (`friction_required` "
        "in result.json); a plan is only real on ground with at least this friction coefficient.",
        "",
        "| problem | " + " | ".join(SOLVER_COLUMNS) + " |",
        "|---|" + "---|" * len(SOLVER_COLUMNS),
    ]
    seen = set()
    for _, name, _, _, faithful, _ in ROWS:
        if name in seen or name not in runs:
            continue
        seen.add(name)
        cells = {
            c["column"]: notes.cell(c["problem"], c["row"], "friction_required")
            for c in row_cells(runs, name, faithful)
        }
        lines.append("| " + " | ".join([f"`{name}`"] + [cells.get(col, "—") for col in SOLVER_COLUMNS]) + " |")
    return lines + [""]


def benchmark_section() -> str:
    lines = [
        "## Benchmarks",
        "",
        "Ratios measured side by side in one run on the 2-core machine "
        "(absolute times drift on shared machines; ratios less so). Files in `benchmarks/results/`.",
        "",
    ]
    for f in sorted(RESULTS.glob("*.json")):
        if f.name == "paper_tables.json":
            continue
        data = json.loads(f.read_text())
        summary = summaries.summarise(f.stem, data) or data.get("summary") or _summarise(f.stem, data)
        if summary:
            lines.append(f"**{f.stem}** (`python benchmarks/{f.stem}.py`):")
            lines += [f"- {k}: {format_cell(v)}" for k, v in summary.items()]
            lines.append("")
    return "\n".join(lines)


def _summarise(stem: str, data: dict) -> dict | None:
    """Headline figures of the collocation and GA benchmark files (they carry no summary)."""
    out = {}
    if stem == "collocation":
        for r in data.get("problems", []):
            stages = r.get("warm_up") or []
            warm = "".join(
                f", after a warm-up on N = {s['changes'].get('intervals', r['N'])} ({s['iterations']} "
                f"iterations, {s['solve_time_s']:.1f} s)"
                for s in stages
            )
            out[r["problem"]] = (
                f"build {r['build_s']:.2f} s, solve {r['solve_s']:.2f} s, {r['iterations']} iterations, "
                f"objective {r['objective']:.4g} (replayed {r['objective_replay']:.4g}), N = {r['N']}"
                f"{warm}, {r['dynamics']} dynamics, {r['status']}"
                f"{'' if r['success'] else ', FLAGGED: ' + r['message'].split(', but ')[-1]}"
            )
        for r in data.get("dynamics_comparison", []):
            out[f"{r['problem']} {r['dynamics']}"] = (
                f"build {r['build_s']:.1f} s, solve {r['solve_s']:.1f} s, {r['iterations']} iterations"
            )
    elif stem == "ga":
        for r in data.get("results", []):
            out[r["problem"]] = (
                f"paper budget {r['evaluations']} evaluations in {r['wall_time_s']:.1f} s "
                f"({r['evals_per_s']:.0f}/s), replayed objective {r['objective_replayed']:.4g}, "
                f"failed rollouts {100 * r['failed_fraction']:.1f} %"
            )
    return out or None


# the golden file's tolerances: |ours - golden| <= atol + rtol |golden|; an absolute floor per
# metric in its unit (a path error near zero is judged by it), a wider relative part for the GA
# (a seeded run, but an evolutionary search amplifies rounding differences between machines)
GOLDEN_ATOL = {
    "max_path_error_pct": 0.01,
    "join_time": 0.05,
    "max_path_error_after_join": 1e-3,
    "peak_power": 1e-3,
    "peak_power1": 1e-3,
    "peak_power2": 1e-3,
    "final_time": 1e-3,
}
GOLDEN_RTOL = {
    "collocation": 0.005,
    "hybrid": 0.005,
    "polynomial": 0.001,
    "ga_paper": 0.05,
    "ga_large": 0.05,
    "shooting": 0.02,
}


def golden(stored: dict) -> dict:
    """The regression test's golden file from a results file: every headline number with its
    tolerance, the run's success, and where it came from."""
    nums = [
        {**c, "atol": GOLDEN_ATOL[c["metric"]], "rtol": GOLDEN_RTOL[c["solver"]]}
        for c in headline_numbers(stored["runs"])
    ]
    return {
        "about": "Headline numbers of the README results table, pinned by tests/test_regression.py; regenerate "
        "deliberately with python benchmarks/paper_tables.py --golden tests/golden/results_table.json "
        "(from benchmarks/results/paper_tables.json) after checking that a change is an improvement.",
        "source_commit": stored.get("commit"),
        "seed": stored.get("seed"),
        "numbers": nums,
    }


def merge_results(new: dict, old: dict | None, seed: int, only: list[str] | None, made: dict) -> dict:
    """The results file: this run's problems over the stored ones (an ``--only`` rerun keeps
    the others), each problem's own wall time, the total recomputed from them, and ``made``
    (the commit and versions the run started from)."""
    data = {"runs": {}, "run_wall_time_s": {}}
    if only and old:
        data["runs"].update(old.get("runs", {}))
        data["run_wall_time_s"].update(old.get("run_wall_time_s", {}))
        if "direct" in old:
            data["direct"] = old["direct"]
    data["runs"].update(new["runs"])
    data["run_wall_time_s"].update(new["run_wall_time_s"])
    if "direct" in new:
        data["direct"] = new["direct"]
    data.update({"seed": seed, **made, "only": only, "wall_time_s": sum(data["run_wall_time_s"].values())})
    return data


# --check: the rows that re-run in well under a minute on the 2-core machine: the planar straight-line
# problems with the deterministic solvers (the quintic polynomial, collocation), and the directly run
# figures (Fig. 4 forward, the polynomial's replays). Not the GA (minutes per row, and a seeded
# evolutionary search amplifies rounding between machines: GOLDEN_RTOL), nor shooting, the hybrid (it
# starts from the GA) or the circles (minutes each).
CHECK_PROBLEMS = ("straight_power", "straight_power_exact", "straight_time", "straight_time_exact")
CHECK_SOLVERS = ("polynomial", "collocation")
# |now - file| <= atol + rtol |file|. The solver's own numbers ("plan": the NLP objective, the
# polynomial's plan, a forward simulation at rtol 1e-10) are those of a converged deterministic solve:
# IPOPT stops at tol 1e-8, and a machine's BLAS, SIMD kernels or derivative build may move the last
# iterates within that (seen: 1e-15 relative between commits and machines, and between the local,
# codegen and expand builds); 1e-6 is far above that and far below any real change (a change of the
# problem or the method moves them by 1e-4 or more). The replayed numbers ("replay": an open-loop
# CVODES run of torques optimal to IPOPT's tolerance) move more where the optimum is flat in the torques
# (seen: 6e-8 relative between derivative builds): 1e-5. Constraint violations and boundary errors
# are near zero and noisy relatively (1 % between builds): absolute, 1e-6 in their units (m, rad, W).
CHECK_TOL = {"plan": (1e-6, 1e-9), "replay": (1e-5, 1e-9), "violation": (0.0, 1e-6)}


def _check_values(row: dict, keys: tuple[str, ...]) -> dict[str, tuple[str, object]]:
    """The checked numbers of a comparison row or direct record: {name: (tolerance kind, value)}."""
    rep = row.get("metrics_replayed") or {}
    out: dict[str, tuple[str, object]] = {"success": ("equal", row.get("success"))}
    if "status" in row:
        out["status"] = ("equal", row["status"])
    for k in ("objective", "objective_replayed", "constraint_violation"):
        if k in row:
            out[k] = ("violation" if k == "constraint_violation" else "plan" if k == "objective" else "replay", row[k])
    for k in keys:
        if k in (row.get("metrics") or {}):
            out[f"metrics.{k}"] = ("plan", row["metrics"][k])
        if k in rep:
            out[f"metrics_replayed.{k}"] = ("replay", rep[k])
    return out


def _differs(kind: str, now, then) -> str | None:
    """Why ``now`` differs from ``then`` beyond the tolerance of ``kind``, or None."""
    if kind == "equal" or now is None or then is None or isinstance(now, (str, bool)):
        return None if now == then else f"{now!r} now, {then!r} in the file"
    if isinstance(now, (list, tuple)):
        if not isinstance(then, (list, tuple)) or len(now) != len(then):
            return f"{now!r} now, {then!r} in the file"
        why = [_differs(kind, a, b) for a, b in zip(now, then)]
        return None if not any(why) else f"{now!r} now, {then!r} in the file"
    rtol, atol = CHECK_TOL[kind]
    d = abs(float(now) - float(then))
    if d <= atol + rtol * abs(float(then)):
        return None
    rel = d / abs(float(then)) if then else float("inf")
    return (
        f"{float(now):.10g} now, {float(then):.10g} in the file (difference {d:.3g}, relative {rel:.3g}; "
        f"tolerance {atol:g} + {rtol:g} x |file|)"
    )


def check_results(stored: dict, new_runs: dict, new_direct: dict) -> list[str]:
    """The differences of the re-run fast rows (``new_runs``: problem -> comparison, and the
    direct records ``new_direct``) from the results file ``stored``, one line each (none: they agree)."""
    keys = {name: tuple(dict.fromkeys(r[2] for r in ROWS if r[1] == name)) for name in CHECK_PROBLEMS}
    bad = []
    for name, comp in new_runs.items():
        old_rows = {r["solver"]: r for r in (stored.get("runs", {}).get(name) or {}).get("rows", [])}
        for row in comp["rows"]:
            old = old_rows.get(row["solver"])
            if old is None:
                bad.append(f"{name} {row['solver']}: not in the results file")
                continue
            then = _check_values(old, keys[name])
            for k, (kind, v) in _check_values(row, keys[name]).items():
                why = _differs(kind, v, then.get(k, (kind, None))[1]) if k in then else "not in the results file"
                if why:
                    bad.append(f"{name} {row['solver']}: {k}: {why}")
    direct_keys = ("final_position", "peak_power", "peak_power_sum")
    for label, rec in new_direct.items():
        old = (stored.get("direct") or {}).get(label)
        if old is None:
            bad.append(f"{label}: not in the results file")
            continue
        then = _check_values(old, direct_keys)
        for k, (kind, v) in _check_values(rec, direct_keys).items():
            why = _differs(kind, v, then[k][1]) if k in then else "not in the results file"
            if why:
                bad.append(f"{label}: {k}: {why}")
        for model, r in (rec.get("replays") or {}).items():  # the polynomial's replays on the other models
            for k, v in r.items():
                o = ((old.get("replays") or {}).get(model) or {}).get(k)
                if isinstance(v, (int, float)) and not isinstance(v, bool) and (why := _differs("replay", v, o)):
                    bad.append(f"{label}: replays.{model}.{k}: {why}")
    return bad


def run_check(stored_path: Path, out: Path) -> int:
    """``--check``: re-run the fast rows into ``out`` and compare them with ``stored_path``; 0 when
    every checked number agrees, else 1 with one line per difference."""
    from sphere_opt.core.jsondata import strict_json

    stored = json.loads(stored_path.read_text())
    t0 = time.perf_counter()
    runs = {}
    for name in CHECK_PROBLEMS:
        print(f"== {name}: {', '.join(CHECK_SOLVERS)}", flush=True)
        # through the results file's JSON, so that non-finite numbers compare as the file holds them
        runs[name] = json.loads(
            strict_json(
                run_compare(PROBLEMS / f"{name}.yaml", out / name, solvers=CHECK_SOLVERS, seed=stored.get("seed", 1))
            )
        )
    direct = json.loads(strict_json(direct_runs()))
    bad = check_results(stored, runs, direct)
    n = sum(len(c["rows"]) for c in runs.values()) + len(direct)
    print(
        f"checked {n} rows against {stored_path} (made at {stored.get('commit')}) in {time.perf_counter() - t0:.0f} s"
    )
    if bad:
        print(f"FAILED: {len(bad)} numbers differ from {stored_path}:", *bad, sep="\n  ", file=sys.stderr)
        return 1
    print("ok: every checked number agrees within its tolerance")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--catalogue-only",
        "--no-solve",
        dest="catalogue_only",
        action="store_true",
        help="solve nothing: rewrite every marked section from benchmarks/results/*.json and problems/",
    )
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=str(ROOT / "out" / "paper_tables"))
    ap.add_argument("--only", nargs="+", help="re-run only these problems, keeping the others' stored results")
    ap.add_argument("--readme", default=str(ROOT / "README.md"), help="the file whose results section is rewritten")
    ap.add_argument(
        "--docs",
        default=str(ROOT / "docs"),
        help="the docs folder whose pages' marked sections are rewritten (results.md, "
        "reference/catalogue.md, benchmarks.md)",
    )
    ap.add_argument("--golden", help="only write the regression test's golden file (from the stored results) here")
    ap.add_argument(
        "--check",
        action="store_true",
        help="re-run the fast rows (the straight-line problems with the polynomial and collocation, and "
        "the directly run figures) into OUT/check and compare them with the results file; exit 1 "
        "naming each number that differs beyond its tolerance; nothing is rewritten",
    )
    ap.add_argument(
        "--results",
        default=str(RESULTS / "paper_tables.json"),
        help="the results file written (read by --check, --golden and --catalogue-only)",
    )
    args = ap.parse_args()
    stored_path = Path(args.results)
    if args.check:
        return run_check(stored_path, Path(args.out) / "check")
    if args.golden:
        atomic_write(Path(args.golden), json.dumps(golden(json.loads(stored_path.read_text())), indent=1) + "\n")
        print(f"{args.golden} written")
        return 0
    readme = Path(args.readme)
    if not args.catalogue_only:
        made = provenance()  # at the start: the code the numbers come from
        new = run_all(Path(args.out), args.seed, args.only)
        old = json.loads(stored_path.read_text()) if stored_path.exists() else None
        data = merge_results(new, old, args.seed, args.only, made)
        stored_path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(stored_path, json.dumps(data, indent=1, default=str) + "\n")
    bodies = {"catalogue": catalogue(PROBLEMS), "benchmarks": benchmark_section()}
    if stored_path.exists():
        stored = json.loads(stored_path.read_text())
        bodies["results"] = results_table(stored["runs"], stored.get("direct"))
    tasks_path = RESULTS / "new_tasks.json"
    if tasks_path.exists():
        bodies["newtasks"] = new_tasks_section(json.loads(tasks_path.read_text()))
    targets = [(readme, ("results", "newtasks"))] + [
        (Path(args.docs) / page, (name,)) for name, page in DOCS_PAGES.items()
    ]
    for path, names in targets:
        text = path.read_text()  # read late: keep edits made meanwhile
        for name in names:
            if name in bodies:
                text = replace_section(text, name, bodies[name], str(path))
        atomic_write(path, text)
        print(f"{path} updated")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

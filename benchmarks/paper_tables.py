"""Regenerate the README's problem catalogue, results table and benchmark ratios.

    python benchmarks/paper_tables.py            # run every paper problem, rewrite README.md
    python benchmarks/paper_tables.py --catalogue-only
    python benchmarks/paper_tables.py --only paper_fig4_forward   # the directly run figures only

Each paper experiment is run through ``sphere_opt.compare.run_compare`` (polynomial, GA at the
paper's budget and a larger one, collocation, hybrid) into ``out/paper_tables/<problem>/``;
the raw numbers go to ``benchmarks/results/paper_tables.json`` with seeds, versions and wall
times, and the README sections between the ``<!-- name:start -->`` markers are rewritten.
"""
from __future__ import annotations

import argparse
import json
import re
import time
from pathlib import Path

from sphere_opt.compare import format_cell, run_compare
from sphere_opt.config import load_config
from sphere_opt.result import atomic_write, versions

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
RESULTS = ROOT / "benchmarks" / "results"

SLEW = "adds a torque slew limit of 10 N m/s (without one the least peak power has no minimiser)"
# (row label, problem file, metric reported, paper value key, paper-faithful GA problem file,
#  how the row's definition departs from the paper's; the file's other choices are in the catalogue)
ROWS = [
    ("Table 2: peak power, straight line [W]", "straight_power", "peak_power", "peak_power_ga", "straight_power", SLEW),
    ("Table 2 on the exact planar model [W]", "straight_power_exact", "peak_power", "peak_power_ga", "straight_power_exact",
     "the exact planar model, not the paper's small-angle one; " + SLEW),
    ("Table 3: least time, straight line [s]", "straight_time", "final_time", "final_time_ga", "straight_time",
     "peak power capped at 6.604 W, the paper's polynomial peak (the paper states no cap); " + SLEW),
    ("Table 3 on the exact planar model [s]", "straight_time_exact", "final_time", "final_time_ga", "straight_time_exact",
     "the exact planar model; the cap and slew limit of Table 3"),
    ("Figs 13-15: circle 3.5 m, max path error [%]", "circle_3p5", "max_path_error_pct", "max_path_error_pct", "circle_3p5_paper", ""),
    ("Figs 16-17: off-path circle 4.5 m, time to join [s]", "circle_4p5_offpath", "join_time", None, "circle_4p5_offpath_paper", ""),
    ("Figs 16-17: off-path circle 4.5 m, max error after joining [m]", "circle_4p5_offpath", "max_path_error_after_join", None,
     "circle_4p5_offpath_paper", ""),
    ("Table 4: circle 4.5 m, peak power motor 1 [W]", "circle_4p5_power", "peak_power1", "peak_power1_after", "circle_4p5_power_paper",
     "one objective, eq 40's peak of |P1| + |P2| (the paper's stage 2 is multi-objective); the 0.05 m tolerance from "
     "t = 10 s, not at every point (the robot starts 1.67 m off the circle); the slew limit. Paper: after its stage 2"),
    ("Table 4: circle 4.5 m, peak power motor 2 [W]", "circle_4p5_power", "peak_power2", "peak_power2_after", "circle_4p5_power_paper",
     "as the row above"),
]


def direct_runs() -> dict:
    """The paper's figures that no optimiser produces, run directly: Fig. 4 (forward dynamics)
    and Figs 6-7 (the polynomial baseline replayed on the exact planar and the full model)."""
    from sphere_opt.config import load_problem, solver_options
    from sphere_opt.solvers import solve

    out = {}
    for name, solver in (("paper_fig4_forward", "simulate"), ("straight_power", "polynomial")):
        problem, cfg = load_problem(PROBLEMS / f"{name}.yaml")
        _, opts = solver_options(cfg, solver)
        t0 = time.perf_counter()
        res = solve(problem, solver, opts)
        rec = {"success": res.success, "message": res.message, "wall_time_s": time.perf_counter() - t0,
               "metrics": res.metrics, "metrics_replayed": res.replay_metrics, "paper": dict(cfg.paper)}
        if "replays" in res.extra:
            rec["replays"] = {k: {kk: v for kk, v in r.items() if not isinstance(v, list)} for k, r in res.extra["replays"].items()}
        out[f"{name}:{solver}"] = rec
    return out


def direct_table(direct: dict) -> list[str]:
    fwd, poly = direct.get("paper_fig4_forward:simulate"), direct.get("straight_power:polynomial")
    lines = ["### The paper's figures run directly", "",
             "| experiment | paper | ours | definition |", "|---|---|---|---|"]
    if fwd:
        x, y = fwd["metrics"]["final_position"]
        lines.append(f"| Fig. 4: forward, 2 N·m on each motor for 20 s from rest: final position (x, y) [m] | plotted only | "
                     f"({format_cell(float(x))}, {format_cell(float(y))}) | as the paper (`paper_fig4_forward`) |")
    if poly:
        ex, full = poly["replays"]["planar_exact"], poly["replays"]["full_3d"]
        lines += [
            f"| Figs 6-7: polynomial peak power as planned (small-angle model) [W] | {format_cell(poly['paper'].get('peak_power_polynomial'))} "
            f"| {format_cell(poly['metrics']['peak_power'])} | quintic X(t), quasi-static inversion (`straight_power`, solver polynomial) |",
            f"| Figs 6-7: polynomial peak power replayed, small-angle / exact planar model [W] | — | "
            f"{format_cell(poly['metrics_replayed']['peak_power'])} / {format_cell(ex['peak_power1'])} | the planned torque, open loop |",
            f"| Fig. 7: speed reached at T = 7 s, exact planar / full model (desired {format_cell(ex['desired_v'])}) [m/s] | — | "
            f"{format_cell(ex['final_v'])} / {format_cell(full['final_v'])} | the planned torque, open loop; tau2 = 0 on the full model |",
        ]
    return lines + [""]


def replace_section(text: str, name: str, body: str) -> str:
    pat = re.compile(rf"(<!-- {name}:start -->\n).*?(<!-- {name}:end -->)", re.S)
    if not pat.search(text):
        raise SystemExit(f"README.md has no <!-- {name}:start/end --> markers")
    return pat.sub(lambda m: m.group(1) + body.rstrip() + "\n" + m.group(2), text)


def catalogue() -> str:
    lines = ["## Problem catalogue", "", "Every file in `problems/`, with the choices it documents "
             "(where the paper is silent or garbled, the choice is made once, in the file, and kept "
             "everywhere).", ""]
    for f in sorted(PROBLEMS.glob("*.yaml")):
        cfg = load_config(f)
        lines.append(f"### `{f.name}` — {cfg.kind}, model `{cfg.model.name}`")
        lines.append("")
        lines.append(" ".join(cfg.description.split()))
        lines.append("")
        lines += [f"- {c}" for c in cfg.choices]
        lines.append("")
    return "\n".join(lines)


def _get(row: dict | None, key: str):
    if not row or not row.get("success") and row.get("metrics_replayed") is None:
        return None
    return (row.get("metrics_replayed") or {}).get(key)


def run_all(out: Path, seed: int, only: list[str] | None = None) -> dict:
    runs: dict[str, dict] = {}
    needed = sorted({r[1] for r in ROWS} | {r[4] for r in ROWS} | {"paper_fig4_forward"})
    if only:
        needed = [n for n in needed if n in only]
    direct = direct_runs() if "paper_fig4_forward" in needed else None
    for name in (n for n in needed if n != "paper_fig4_forward"):
        path = PROBLEMS / f"{name}.yaml"
        if not path.exists():
            print(f"skip {name}: no problem file")
            continue
        solvers = None if not name.endswith("_paper") else ("ga_paper",)
        t0 = time.perf_counter()
        print(f"== {name}", flush=True)
        runs[name] = run_compare(path, out / name, solvers=solvers, seed=seed)
        print(f"   {time.perf_counter() - t0:.1f} s", flush=True)
    return {"runs": runs, **({"direct": direct} if direct else {})}


def results_table(runs: dict, direct: dict | None = None) -> str:
    def rowmap(comp):
        return {r["solver"]: r for r in comp["rows"]} if comp else {}

    head = ["experiment", "paper", "polynomial", "GA (paper-faithful)", "GA (ours, larger)", "collocation", "hybrid",
            "departs from the paper (every file's choices: catalogue)"]
    lines = ["## Results: paper vs GA vs collocation", "",
             "Regenerate with `python benchmarks/paper_tables.py` (seed, versions and wall times in "
             "`benchmarks/results/paper_tables.json`). Every number is measured on the CVODES replay "
             "of the solver's torques, not on the solver's own grid.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for label, name, key, paper_key, faithful, departs in ROWS:
        comp = runs.get(name)
        if comp is None:
            continue
        rm, fm = rowmap(comp), rowmap(runs.get(faithful))
        paper = comp["paper"].get(paper_key) if paper_key else None
        cells = [label, format_cell(paper), format_cell(_get(rm.get("polynomial"), key)), format_cell(_get(fm.get("ga_paper"), key)),
                 format_cell(_get(rm.get("ga_large"), key)), format_cell(_get(rm.get("collocation"), key)),
                 format_cell(_get(rm.get("hybrid"), key)), f"`{name}`" + (f": {departs}" if departs else ": no").replace("|", "\\|")]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "A dash: not applicable, or no replay. Numbers of runs that ended flagged (infeasible, or a replay that disagrees with the solver) are shown too: each run's status is in `out/paper_tables/<problem>/comparison.md`."
              + "".join(f" On `{n}` every run is flagged." for n, comp in runs.items()
                        if comp["rows"] and not any(r.get("success") for r in comp["rows"])), ""]
    lines += direct_table(direct or {})
    lines += ["### GA against collocation", "",
              "Objective gap of the GA's replayed optimum over collocation's (%), wall-time ratio "
              "GA / collocation, and the evaluations the GA needed to come within 1 % and 5 % of the "
              "collocation optimum (— : never, within its budget). Infeasible GA results are left out.", "",
              "| problem | GA budget | gap [%] | time ratio | evals to 5 % | evals to 1 % |", "|---|---|---|---|---|---|"]
    for name, comp in runs.items():
        for r in comp["rows"]:
            if r["solver"].startswith("ga") and "gap_pct" in r and r.get("success"):
                lines.append(f"| {name} | {r['solver']} | {format_cell(r['gap_pct'])} | {format_cell(r['time_ratio'])} | "
                             f"{format_cell(r['evals_to_5pct'])} | {format_cell(r['evals_to_1pct'])} |")
    lines.append("")
    return "\n".join(lines)


def benchmark_section() -> str:
    lines = ["## Benchmarks", "", "Ratios measured side by side in one run on the 2-core machine "
             "(absolute times drift on shared machines; ratios less so). Files in `benchmarks/results/`.", ""]
    for f in sorted(RESULTS.glob("*.json")):
        if f.name == "paper_tables.json":
            continue
        data = json.loads(f.read_text())
        summary = data.get("summary") or _summarise(f.stem, data)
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
            warm = "".join(f", after a warm-up on N = {s['changes'].get('intervals', r['N'])} ({s['iterations']} "
                           f"iterations, {s['solve_time_s']:.1f} s)" for s in stages)
            out[r["problem"]] = (f"build {r['build_s']:.2f} s, solve {r['solve_s']:.2f} s, {r['iterations']} iterations, "
                                 f"objective {r['objective']:.4g} (replayed {r['objective_replay']:.4g}), N = {r['N']}"
                                 f"{warm}, {r['dynamics']} dynamics, {r['status']}"
                                 f"{'' if r['success'] else ', FLAGGED: ' + r['message'].split(', but ')[-1]}")
        for r in data.get("dynamics_comparison", []):
            out[f"{r['problem']} {r['dynamics']}"] = f"build {r['build_s']:.1f} s, solve {r['solve_s']:.1f} s, {r['iterations']} iterations"
    elif stem == "ga":
        for r in data.get("results", []):
            out[r["problem"]] = (f"paper budget {r['evaluations']} evaluations in {r['wall_time_s']:.1f} s "
                                 f"({r['evals_per_s']:.0f}/s), replayed objective {r['objective_replayed']:.4g}, "
                                 f"failed rollouts {100 * r['failed_fraction']:.1f} %")
    return out or None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--catalogue-only", action="store_true")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=str(ROOT / "out" / "paper_tables"))
    ap.add_argument("--only", nargs="+", help="re-run only these problems, keeping the others' stored results")
    args = ap.parse_args()
    readme = ROOT / "README.md"
    if not args.catalogue_only:
        t0 = time.perf_counter()
        data = run_all(Path(args.out), args.seed, args.only)
        if args.only and (RESULTS / "paper_tables.json").exists():
            old = json.loads((RESULTS / "paper_tables.json").read_text())
            data["runs"] = {**old["runs"], **data["runs"]}
            data.setdefault("direct", old.get("direct"))
        data.update({"seed": args.seed, "versions": versions(), "wall_time_s": time.perf_counter() - t0})
        RESULTS.mkdir(parents=True, exist_ok=True)
        atomic_write(RESULTS / "paper_tables.json", json.dumps(data, indent=1, default=str) + "\n")
    text = replace_section(readme.read_text(), "catalogue", catalogue())  # read late: keep edits made meanwhile
    if (RESULTS / "paper_tables.json").exists():
        stored = json.loads((RESULTS / "paper_tables.json").read_text())
        text = replace_section(text, "results", results_table(stored["runs"], stored.get("direct")))
    text = replace_section(text, "benchmarks", benchmark_section())
    atomic_write(readme, text)
    print("README.md updated")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

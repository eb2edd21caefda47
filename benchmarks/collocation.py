"""Benchmark of the collocation solver on every shipped optimize problem.

For each problem but the ``*_paper`` variants (its own ``collocation:`` section): build time,
solve time (IPOPT only, the build excluded; both summed over any warm-up stages, which are
listed too), the whole call's wall and CPU time (``wall_s``, ``cpu_s``: build, solves, replay;
the machine is shared, CPU time is what the work costs), which derivatives IPOPT got
(``nlp_build``: ``local``, as a first run's: the benchmark runs in an empty cache of its own,
unless ``--user-cache``, which takes ``$SPHERE_OPT_CACHE`` as it is and so ``codegen`` where its
compiled library is there; ``nlp_builds.py`` measures the second run), the CPU time IPOPT
spent in each NLP function in the last stage (``last_stage_eval_cpu_s``: f, g, grad_f, jac_g, hess_l; the rest of its time is its
own algebra, mostly MUMPS), IPOPT iterations, the NLP objective and the objective recomputed on the CVODES
replay, the boundary errors, N and degree. ``--dynamics`` also measures the implicit against
the explicit form of the full model's dynamics on one circle problem (expression nodes, build
and solve time, iterations).

    python benchmarks/collocation.py [--only NAME ...] [--dynamics] [--skip-full] [--user-cache]

Writes ``benchmarks/results/collocation.json`` and prints a table.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from meta import RESULTS, ROOT, finish, header

from sphere_opt.io.config import load_config, load_problem, solver_options, variant_base
from sphere_opt.solvers import collocation as colloc
from sphere_opt.solvers import solve
from sphere_opt.studies.compare import phase_times

OUT = RESULTS / "collocation.json"


def optimize_problems() -> list[Path]:
    """The optimize problems, without the variants (``extends:``, the ``*_paper`` files): those
    exist for the paper-faithful GA (the paper's GA bounds); collocation's yardstick is their base."""
    return [
        p
        for p in sorted((ROOT / "problems").glob("*.yaml"))
        if load_config(p).kind == "optimize" and variant_base(p) is None
    ]


def run(path: Path, **override) -> dict:
    problem, cfg = load_problem(path)
    _, opts = solver_options(cfg, "collocation")
    opts = opts.model_copy(update=override)
    colloc.CACHE.clear()  # measure the build
    w, c = time.perf_counter(), time.process_time()
    r = solve(problem, "collocation", opts)
    w, c = time.perf_counter() - w, time.process_time() - c
    ist = colloc.CACHE.solvers()[-1].solver.stats()  # the last stage's IPOPT
    evals = {
        k[len("t_proc_nlp_") :]: v for k, v in ist.items() if k.startswith("t_proc_nlp_") and k != "t_proc_nlp_grad"
    }
    m, rm = r.metrics, r.replay_metrics or {}
    stages = r.stats.get("warm_up", [])
    row = {
        "problem": problem.name,
        "model": problem.model.name,
        "success": r.success,
        "status": r.status,
        "message": r.message,
        "scheme": opts.scheme,
        "degree": opts.degree,
        "N": opts.resolved(problem).intervals,  # a file without one: from the horizon
        "dynamics": r.settings["dynamics_form"],
        "build": opts.build,
        "nlp_build": r.settings["nlp_build"],
        "regularization": opts.resolved(problem).regularization,
        "wall_s": w,
        "cpu_s": c,
        "last_stage_eval_cpu_s": evals,
        **phase_times(r),  # build_s, solve_s (summed over the warm-up stages), replay_s
        "iterations": r.stats.get("iterations_total", r.stats["iterations"]),
        "n_variables": r.stats["n_variables"],
        "warm_up": stages,
        "objective": m["objective"],
        "objective_replay": rm.get("objective"),
        "boundary_error": m["boundary_error"],
        "boundary_error_replay": rm.get("boundary_error"),
        "final_time": m["final_time"],
        "peak_power1": rm.get("peak_power1"),
        "peak_power2": rm.get("peak_power2"),
        "peak_power_sum": rm.get("peak_power_sum"),
    }
    for k in ("max_path_error", "max_path_error_pct", "join_time", "max_path_error_after_join", "swept_angle"):
        if k in m:
            row[k] = m[k]
            row[f"{k}_replay"] = rm.get(k)
    return row


def dynamics_comparison(path: Path) -> list[dict]:
    """Implicit (Kane's M udot = f) against explicit (udot = M^-1 f) collocation."""
    problem, _ = load_problem(path)
    m = problem.model
    rows = []
    for form in ("implicit", "explicit"):
        row = run(path, dynamics=form)
        fn = m.implicit if form == "implicit" else m.ode
        row.update({"form": form, "model_nodes": fn.n_nodes(), "model_instructions": fn.n_instructions()})
        rows.append(row)
    return rows


def fmt(v, spec=".4g"):
    return "-" if v is None else (format(v, spec) if isinstance(v, float) else str(v))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", help="problem names to run")
    ap.add_argument("--skip-full", action="store_true", help="planar problems only")
    ap.add_argument("--dynamics", action="store_true", help="also compare implicit and explicit dynamics")
    ap.add_argument(
        "--user-cache",
        action="store_true",
        help="use $SPHERE_OPT_CACHE as it is (compiled NLPs found there are loaded), not an empty one",
    )
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="sphere_opt_") as empty:
        if not args.user_cache:  # every row a first run, whatever earlier runs left in the user's cache
            os.environ["SPHERE_OPT_CACHE"] = empty
        measure(args)


def measure(args) -> None:
    t_run, out, rows = time.perf_counter(), header(), []
    out["cache"] = "the user's ($SPHERE_OPT_CACHE)" if args.user_cache else "empty (a first run)"
    for path in optimize_problems():
        if args.only and path.stem not in args.only:
            continue
        if args.skip_full and "circle" in path.stem:
            continue
        t0 = time.perf_counter()
        rows.append(run(path))
        print(f"{path.stem}: done in {time.perf_counter() - t0:.1f} s", flush=True)
    out["problems"] = rows
    if args.dynamics:
        out["dynamics_comparison"] = dynamics_comparison(ROOT / "problems" / "circle_3p5.yaml")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    if OUT.exists() and args.only:  # keep the rows of problems not re-run
        old = json.loads(OUT.read_text())
        keep = [r for r in old.get("problems", []) if r["problem"] not in {r2["problem"] for r2 in rows}]
        out["problems"] = sorted(keep + rows, key=lambda r: r["problem"])
        if "dynamics_comparison" not in out and "dynamics_comparison" in old:
            out["dynamics_comparison"] = old["dynamics_comparison"]
    finish(out, time.perf_counter() - t_run)
    OUT.write_text(json.dumps(out, indent=2) + "\n")

    hdr = (
        f"{'problem':28s} {'N':>4s} {'d':>2s} {'build s':>8s} {'solve s':>8s} {'iter':>5s} "
        f"{'objective':>10s} {'replayed':>10s} {'bc err':>9s} {'bc replay':>9s} {'max err %':>9s} ok"
    )
    print(hdr)
    print("-" * len(hdr))
    for r in out["problems"]:
        print(
            f"{r['problem']:28s} {r['N']:4d} {r['degree']:2d} {r['build_s']:8.2f} {r['solve_s']:8.2f} "
            f"{r['iterations']:5d} {fmt(r['objective']):>10s} {fmt(r['objective_replay']):>10s} "
            f"{fmt(r['boundary_error'], '.2e'):>9s} {fmt(r['boundary_error_replay'], '.2e'):>9s} "
            f"{fmt(r.get('max_path_error_pct_replay'), '.3g'):>9s} {'yes' if r['success'] else 'NO'}"
        )
    for r in out.get("dynamics_comparison", []):
        print(
            f"dynamics {r['form']:8s}: {r['model_nodes']} nodes, build {r['build_s']:.1f} s, "
            f"solve {r['solve_s']:.1f} s, {r['iterations']} iterations, objective {r['objective']:.5g}"
        )
    print(f"wrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()

"""How to build the full-model collocation NLP: build time, IPOPT time per iteration, totals.

For each circle problem at its file's N (with its warm-up stages), every ``build`` of the
collocation solver (``sphere_opt.nlp.collocation.BUILDS``):

* ``expand``: the whole NLP expanded to SX, CasADi's AD of that (the former default);
* ``mx``: the mapped MX graph, CasADi's AD of it, no expansion;
* ``local``: the derivatives assembled from each interval's and point's own SX derivatives,
  mapped (``transcription.local``), run in CasADi's virtual machine (the default);
* ``codegen``: the same compiled to C with gcc -O1 and cached on disk, run twice, each in a new
  process: ``codegen-cold`` starts from an empty cache (it compiles), ``codegen-warm`` finds the
  library by the NLP's fingerprint and builds nothing;
* ``auto`` (the default, what ``python -m sphere_opt solve`` runs), twice, each in a new process,
  in a cache of its own: ``auto-first`` starts from an empty cache, so it solves with ``local``
  derivatives and, once a stage has spent 0.5 s evaluating them, compiles them in a
  background process; ``auto-second`` starts once those compiles have ended (``wait_s``: how long
  after the first run's process they did) and loads them.

Each run is a new Python process (``--one``), so the process wall time (imports, build, solve,
replay) is the user's cold-start time. Objectives are checked against
``benchmarks/results/collocation.json``. The machine is shared: runs are side by side in one
invocation, each once unless ``--repeats`` (then the min); read the ratios.

``--build-cpu`` then times the builds alone, wall and CPU (this process plus the C compiler),
each problem and build in a new process, into the same file's ``build_cpu``: on a loaded
machine the CPU time says what a build costs.

    python benchmarks/nlp_builds.py [--only NAME ...] [--runs R ...] [--repeats K]
    python benchmarks/nlp_builds.py --build-cpu [--runs local mx codegen-cold codegen-warm]

Writes ``benchmarks/results/nlp_builds.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from meta import RESULTS, ROOT, finish, header

PROBLEMS = ("circle_3p5", "circle_4p5_offpath", "circle_4p5_power")
RUNS = ("expand", "mx", "local", "codegen-cold", "codegen-warm", "auto-first", "auto-second")
SECOND_RUNS = ("codegen-warm", "auto-second")  # they reuse what the run before them compiled


def one(name: str, build: str) -> dict:
    """Solve one problem with one build in this process; the row of the results file."""
    from sphere_opt.io.config import load_problem, solver_options
    from sphere_opt.solvers import collocation as colloc
    from sphere_opt.studies.compare import phase_times

    problem, cfg = load_problem(ROOT / "problems" / f"{name}.yaml")
    _, opts = solver_options(cfg, "collocation")
    opts = opts.model_copy(update={"build": build})
    r = colloc.solve(problem, opts)
    s = r.stats
    stages = s.get("warm_up", [])
    ip, _, _ = colloc.CACHE.get_or_build(problem, opts)
    ist = ip.solver.stats()
    iters = s.get("iterations_total", s["iterations"])
    times = phase_times(r)  # summed over the warm-up stages
    solve_s = times["solve_s"]
    return {
        "problem": name,
        "build": build,
        "nlp_build": r.settings["nlp_build"],
        "background_compile": any(x.get("nlp_background_compile") for x in [*stages, s.to_dict()]),
        "success": r.success,
        "objective": r.metrics["objective"],
        "build_s": times["build_s"],
        "solve_s": solve_s,
        "iterations": iters,
        "solve_per_iteration_s": solve_s / max(iters, 1),
        "replay_s": s["replay_time_s"],
        "final_stage_function_s": {k[7:]: v for k, v in ist.items() if k.startswith("t_wall_nlp") and v > 0},
    }


def build_only(name: str, build: str) -> dict:
    """Wall and CPU time of building every NLP of one problem (its stages, then its own) in this
    process: the CPU time is what the build costs, which a loaded machine inflates far less."""
    from sphere_opt.io.config import load_problem, solver_options
    from sphere_opt.solvers import collocation as colloc

    problem, cfg = load_problem(ROOT / "problems" / f"{name}.yaml")
    _, opts = solver_options(cfg, "collocation")
    opts = opts.model_copy(update={"build": build})

    def cpu():  # this process and its finished children (the C compiler)
        ch = resource.getrusage(resource.RUSAGE_CHILDREN)
        return time.process_time() + ch.ru_utime + ch.ru_stime

    w, c = time.perf_counter(), cpu()
    for o in [opts.stage(k) for k in range(len(opts.warm_up))] + [opts]:
        colloc.CACHE.get_or_build(problem, o)
    return {"problem": name, "build": build, "build_wall_s": time.perf_counter() - w, "build_cpu_s": cpu() - c}


def run_child(name: str, build: str, cache: str, mode: str = "--one") -> dict:
    t0 = time.perf_counter()
    env = {
        **os.environ,
        "SPHERE_OPT_CACHE": cache,  # the auto runs measure auto's background compile
        "SPHERE_OPT_BACKGROUND_COMPILE": "1" if build == "auto" else "0",
    }
    proc = subprocess.run([sys.executable, __file__, mode, name, build], capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{name} {build}: {proc.stderr.strip().splitlines()[-1]}")
    row = json.loads(proc.stdout.strip().splitlines()[-1])
    row["process_wall_s"] = wall
    return row


def wait_for_background(cache: str, timeout: float = 600.0) -> float:
    """Seconds until no background compile is pending in ``cache`` (``dynamics.background``)."""
    t0 = time.perf_counter()
    from sphere_opt.dynamics.background import MARKER

    while list(Path(cache).glob(f"*{MARKER}")) and time.perf_counter() - t0 < timeout:
        time.sleep(0.2)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--one", nargs=2, metavar=("NAME", "BUILD"), help=argparse.SUPPRESS)
    ap.add_argument("--build-one", nargs=2, metavar=("NAME", "BUILD"), help=argparse.SUPPRESS)
    ap.add_argument(
        "--build-cpu",
        action="store_true",
        help="only time the builds (wall and CPU, a new process each) into the file's build_cpu",
    )
    ap.add_argument("--only", nargs="*", default=list(PROBLEMS))
    ap.add_argument("--runs", nargs="*", default=list(RUNS), choices=RUNS)
    ap.add_argument("--repeats", type=int, default=1)
    a = ap.parse_args()
    if a.one:
        print(json.dumps(one(a.one[0], a.one[1])))
        return
    if a.build_one:
        print(json.dumps(build_only(a.build_one[0], a.build_one[1])))
        return
    if a.build_cpu:
        path = RESULTS / "nlp_builds.json"
        out = json.loads(path.read_text())
        rows, t0 = [], time.perf_counter()
        with tempfile.TemporaryDirectory(prefix="sphere_opt_nlp_") as cache:
            for name in a.only:
                for run in a.runs:
                    rows.append({**run_child(name, run.split("-")[0], cache, "--build-one"), "run": run})
                    print(
                        f"{name:20s} {run:13s} build {rows[-1]['build_wall_s']:7.2f} s wall, "
                        f"{rows[-1]['build_cpu_s']:7.2f} s CPU",
                        flush=True,
                    )
        out["build_cpu"] = {**header(), "rows": rows, "wall_time_s": time.perf_counter() - t0}
        path.write_text(json.dumps(out, indent=2) + "\n")
        return
    t_start = time.perf_counter()
    out = {**header(), "description": __doc__.split("\n\n")[0], "repeats": a.repeats, "rows": []}
    ref = {r["problem"]: r for r in json.loads((RESULTS / "collocation.json").read_text())["problems"]}
    for name in a.only:
        for rep in range(a.repeats):
            with (
                tempfile.TemporaryDirectory(prefix="sphere_opt_nlp_") as cache,
                tempfile.TemporaryDirectory(prefix="sphere_opt_auto_") as auto_cache,
            ):
                for run in a.runs:
                    where, extra = (auto_cache if run.startswith("auto") else cache), {}
                    if run == "auto-second":
                        extra["wait_s"] = wait_for_background(auto_cache)
                    row = run_child(name, run.split("-")[0], where)
                    row.update(
                        run=run,
                        repeat=rep,
                        total_s=row["build_s"] + row["solve_s"],
                        **extra,
                        objective_ref=ref.get(name, {}).get("objective"),
                    )
                    if row["objective_ref"]:
                        row["objective_rel_diff"] = abs(row["objective"] - row["objective_ref"]) / abs(
                            row["objective_ref"]
                        )
                    out["rows"].append(row)
                    print(
                        f"{name:20s} {run:13s} build {row['build_s']:7.2f} s  solve {row['solve_s']:7.2f} s  "
                        f"{row['iterations']:4d} it  {1e3 * row['solve_per_iteration_s']:6.1f} ms/it  "
                        f"process {row['process_wall_s']:7.2f} s  obj {row['objective']:.8g}"
                        f"  {'ok' if row['success'] else 'FLAGGED'}",
                        flush=True,
                    )
    best = {}
    for r in out["rows"]:  # min over repeats
        k = (r["problem"], r["run"])
        if k not in best or r["total_s"] < best[k]["total_s"]:
            best[k] = r
    out["best"] = {
        f"{p}/{r}": {
            k: v[k]
            for k in (
                "build_s",
                "solve_s",
                "iterations",
                "solve_per_iteration_s",
                "total_s",
                "process_wall_s",
                "objective",
            )
        }
        for (p, r), v in best.items()
    }
    out["pick_by_total"] = {
        p: min((r for (q, r) in best if q == p and r not in SECOND_RUNS), key=lambda r: best[(p, r)]["total_s"])
        for p in a.only
    }
    finish(out, time.perf_counter() - t_start)
    (RESULTS / "nlp_builds.json").write_text(json.dumps(out, indent=2) + "\n")
    print(
        f"wrote {(RESULTS / 'nlp_builds.json').relative_to(ROOT)}; pick (cold cache) by total: {out['pick_by_total']}"
    )


if __name__ == "__main__":
    main()

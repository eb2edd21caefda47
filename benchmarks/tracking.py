"""Closed-loop tracking benchmark -> benchmarks/results/tracking.json, docs/figures/tracking_mismatch.png.

    python benchmarks/tracking.py            # circle_3p5, straight_power, figure8; Mp x 1.0 ... 1.2
    python benchmarks/tracking.py --quick    # circle_3p5 only, Mp x 1.0 and 1.1
    python benchmarks/tracking.py --figure   # redraw the figure from tracking.json
    python benchmarks/tracking.py --steps    # re-measure the NMPC step times (3.) alone

1. **Plans.** Each problem solved once with its file's own solver (collocation) into a
   temporary folder.
2. **Error against mismatch.** Each plan tracked in MuJoCo with the pendulum mass scaled by each
   factor, by the open loop, TVLQR (0.02 s period) and NMPC (2 s horizon, 0.1 s period,
   real-time iterations): the largest and RMS path error, the largest distance to the plan
   (the figure: a path error includes the plan's own, 0.18 m on figure8).
3. **NMPC step times** on circle_3p5 under Mp x 1.1, real-time iterations and up to 10 IPOPT
   iterations per step: wall and CPU time per step (median, p99, max), deadline misses. The
   machine is shared: the CPU time is the step's cost, the wall time includes the wait for a core.
4. **The issue's criterion**: circle_3p5 with --mismatch Mp=1.1 in MuJoCo, as `sphere-opt track`
   gives it (the same call), for TVLQR and NMPC, with the open loop's error beside each.

Seeds: the plans are deterministic (collocation); no noise is drawn (seed 0 recorded).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from meta import RESULTS, ROOT, finish, header

from sphere_opt.core.jsondata import jsonable
from sphere_opt.io.config import load_problem
from sphere_opt.io.result import atomic_write, save_result
from sphere_opt.solvers import solve
from sphere_opt.studies.tracking.folder import track

PROBLEMS = ("circle_3p5", "straight_power", "figure8")
FACTORS = (1.0, 1.05, 1.1, 1.2)
NMPC = {"rti": True}  # the defaults otherwise: 2 s horizon, 0.1 s period
KEYS = ("max_path_error", "rms_path_error", "max_tracking_error", "terminal_position_error", "time_saturated")
STEP_KEYS = (
    "step_time_median",
    "step_time_p99",
    "step_time_max",
    "step_cpu_time_median",
    "step_cpu_time_p99",
    "deadline",
    "deadline_misses",
)


def plan(name: str, where: Path) -> Path:
    problem, _ = load_problem(ROOT / "problems" / f"{name}.yaml")
    res = solve(problem)
    print(f"{name}: {res}", flush=True)
    return save_result(res, where / name, figures=False)


def figure(sweep: dict, path: Path) -> None:
    from sphere_opt.io.plots import _plt, _save

    plt = _plt()
    fig, axes = plt.subplots(1, len(sweep), figsize=(4.2 * len(sweep), 3.8), squeeze=False)
    for ax, (name, rows) in zip(axes[0], sweep.items()):
        for ctrl, style in (("open_loop", "r--o"), ("tvlqr", "b-s"), ("nmpc", "k-^")):
            pts = [(r["factor"], r["max_tracking_error"]) for r in rows if r["controller"] == ctrl]
            ax.plot(*zip(*pts), style, ms=4, lw=1, label=ctrl)
        ax.set(
            xlabel="pendulum mass factor (Mp plant / Mp plan)", ylabel="largest distance to the plan [m]", title=name
        )
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Tracking a collocation plan in MuJoCo with a heavier pendulum", fontsize=10)
    _save(fig, path)


def step_times(circle: Path) -> dict:
    """NMPC's step times on circle_3p5 under Mp x 1.1 in MuJoCo (real-time iterations, and up to 10)."""
    steps = {}
    for label, opts in (("rti", NMPC), ("max_iter_10", {**NMPC, "rti": False, "max_iter": 10})):
        s = track(circle, "nmpc", "mujoco", {"Mp": 1.1}, nmpc_options=opts, baseline=False, write=False).summary
        steps[label] = {k: s[k] for k in (*STEP_KEYS, "max_path_error")}
        print("nmpc steps", label, steps[label], flush=True)
    return steps


def steps_only() -> None:
    """Re-measure the step times alone (section 3) into tracking.json, with their own commit and
    load: a run on a quieter machine than the whole benchmark's."""
    path = RESULTS / "tracking.json"
    out = json.loads(path.read_text())
    head = header()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        steps = step_times(plan("circle_3p5", Path(tmp)))
    finish(head, time.perf_counter() - t0)
    out["nmpc_step_times"] = {**steps, "measured": {k: head[k] for k in ("commit", "machine", "wall_time_s")}}
    atomic_write(path, json.dumps(jsonable(out), indent=2) + "\n")
    print(f"written {path}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--figure", action="store_true")
    ap.add_argument("--steps", action="store_true")
    args = ap.parse_args()
    if args.steps:
        steps_only()
        return
    if args.figure:
        figure(
            json.loads((RESULTS / "tracking.json").read_text())["sweep"],
            ROOT / "docs" / "figures" / "tracking_mismatch.png",
        )
        return
    problems, factors = (PROBLEMS[:1], (1.0, 1.1)) if args.quick else (PROBLEMS, FACTORS)
    out = {**header(), "nmpc_options": NMPC, "plant": "mujoco", "seed": 0}
    t0 = time.perf_counter()
    sweep: dict[str, list] = {}
    with tempfile.TemporaryDirectory() as tmp:
        plans = {name: plan(name, Path(tmp)) for name in problems}
        for name, folder in plans.items():
            sweep[name] = []
            for f in factors:
                for ctrl in ("open_loop", "tvlqr", "nmpc"):
                    s = track(folder, ctrl, "mujoco", {"Mp": f}, nmpc_options=NMPC, baseline=False, write=False)
                    row = {"controller": ctrl, "factor": f, **{k: s.summary[k] for k in KEYS + STEP_KEYS}}
                    sweep[name].append(row)
                    print(name, ctrl, f, {k: f"{row[k]:.3g}" for k in KEYS}, flush=True)
        circle = plans["circle_3p5"]
        steps = step_times(circle)
        crit = {}
        for ctrl in ("tvlqr", "nmpc"):
            s = track(circle, ctrl, "mujoco", {"Mp": 1.1}, nmpc_options=NMPC, write=False).summary
            crit[ctrl] = {
                "max_path_error": s["max_path_error"],
                "open_loop_max_path_error": s["open_loop"]["max_path_error"],
                "open_loop_error_ratio": s["open_loop_error_ratio"],
                "command": f"sphere-opt track out/circle_3p5_collocation --controller {ctrl} --plant mujoco "
                "--mismatch Mp=1.1" + (" --rti" if ctrl == "nmpc" else ""),
            }
            print("criterion", ctrl, crit[ctrl], flush=True)
    out.update({"sweep": sweep, "nmpc_step_times": steps, "criterion": crit})
    finish(out, time.perf_counter() - t0)
    name = "tracking_quick.json" if args.quick else "tracking.json"
    atomic_write(RESULTS / name, json.dumps(jsonable(out), indent=2) + "\n")
    if not args.quick:
        figure(sweep, ROOT / "docs" / "figures" / "tracking_mismatch.png")
    print(f"written {RESULTS / name}")


if __name__ == "__main__":
    main()

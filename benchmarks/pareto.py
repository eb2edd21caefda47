"""The straight line's front of final time against peak power, traced two ways (paper sections 8-9).

    python benchmarks/pareto.py [--problem problems/straight_time.yaml] [--workers 2]

* collocation: an epsilon-constraint sweep (least time under each power cap), climbing from the
  front's low-power end (least peak power at any T in [T_min, T_max]), warm-started along chains,
  the chains run through a ``concurrent.futures`` executor; caps below that end are infeasible;
* NSGA-II over the cubic-spline torque knots with T a gene.

Writes ``benchmarks/results/pareto.json`` (both fronts, hypervolumes against one reference point,
wall times, seeds, versions) and ``docs/figures/pareto_straight.png``.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from sphere_opt.core.dominance import non_dominated
from sphere_opt.core.provenance import versions
from sphere_opt.io.result import atomic_write
from sphere_opt.studies.pareto import collocation_front, hypervolume, nsga_front

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default=str(ROOT / "problems" / "straight_time.yaml"))
    ap.add_argument(
        "--caps", type=float, nargs="+", default=[2.0, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.604, 7.5, 9.0, 11.0, 14.0]
    )
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--pop", type=int, default=60)
    ap.add_argument("--gens", type=int, default=150)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()

    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as ex:
        col = collocation_front(args.problem, args.caps, executor=ex, n_chains=args.workers)
    t_col = time.perf_counter() - t0
    t0 = time.perf_counter()
    ga_pts, ga_stats = nsga_front(
        args.problem, {"pop_size": args.pop, "n_gen": args.gens, "n_runs": 1, "seed": args.seed}
    )
    t_ga = time.perf_counter() - t0

    C = np.array([[r["final_time"], r["peak_power"]] for r in col if r["success"]])
    G = np.array([[p["final_time"], p["peak_power"]] for p in ga_pts]) if ga_pts else np.zeros((0, 2))
    C, G = C[non_dominated(C)], (G[non_dominated(G)] if len(G) else G)
    allp = np.vstack([C, G]) if len(G) else C
    ref = 1.05 * allp.max(axis=0)
    out = {
        "problem": Path(args.problem).stem,
        "reference_point": ref.tolist(),
        "collocation": {
            "front": C.tolist(),
            "hypervolume": hypervolume(C, ref),
            "wall_time_s": t_col,
            "solves": col,
            "workers": args.workers,
        },
        "nsga2": {
            "front": G.tolist(),
            "hypervolume": hypervolume(G, ref) if len(G) else 0.0,
            "wall_time_s": t_ga,
            "pop_size": args.pop,
            "n_gen": args.gens,
            "seed": args.seed,
            "stats": ga_stats,
        },
        "versions": versions(),
    }
    out["summary"] = {
        "collocation front hypervolume": out["collocation"]["hypervolume"],
        "NSGA-II front hypervolume": out["nsga2"]["hypervolume"],
        "collocation low-power end (T [s], P [W])": next(
            f"{r['final_time']:.4g}, {r['peak_power']:.4g}" for r in col if r.get("end_point")
        ),
        "caps infeasible (below the low-power end) [W]": [r["cap"] for r in col if r["final_time"] is None],
        "caps failed": [r["cap"] for r in col if r["final_time"] is not None and not r["success"]],
        "collocation sweep wall time [s]": t_col,
        "NSGA-II wall time [s]": t_ga,
        "reference point (T [s], P [W])": ", ".join(f"{v:.3g}" for v in ref),
    }
    res_dir = ROOT / "benchmarks" / "results"
    res_dir.mkdir(parents=True, exist_ok=True)
    atomic_write(res_dir / "pareto.json", json.dumps(out, indent=1, default=float) + "\n")

    from sphere_opt.io.plots import _plt, _save

    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(C[:, 0], C[:, 1], "o-", label=f"collocation ε-constraint (HV {out['collocation']['hypervolume']:.3g})")
    if len(G):
        o = np.argsort(G[:, 0])
        ax.plot(G[o, 0], G[o, 1], "s--", label=f"NSGA-II, T a gene (HV {out['nsga2']['hypervolume']:.3g})")
    ax.plot(7.0, 6.604, "k*", ms=10, label="paper: polynomial (7 s, 6.604 W)")
    ax.plot(5.538, 6.604, "kx", ms=9, label="paper: GA least time (5.538 s)")
    ax.set(xlabel="final time T [s]", ylabel="peak motor power [W]", title="straight line: time vs peak power")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    figdir = ROOT / "docs" / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    _save(fig, figdir / "pareto_straight.png")
    for k, v in out["summary"].items():
        print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

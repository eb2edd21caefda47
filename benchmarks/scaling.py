"""How the collocation build and solve grow with N, on one planar and one full-model problem.

``straight_power`` (planar, least peak power) and ``circle_3p5`` (full 3-D model, path error),
each with its file's settings but N = 50, 100, 200, 400 intervals (Radau, degree 3), no warm-up
stages. For each N: the build time of the ``local`` build (what the default ``auto`` does when no
compiled library of the NLP is cached on disk; forced here, so that a cache left by an earlier
run does not change the figures) and, up to ``--expand-max``,
of the former one (``expand``, the whole NLP expanded to SX; its build only, the NLP is the
same), IPOPT's time and iteration count, and the NLP's size. The machine is shared: each point
is the min of ``--repeats`` runs, the builds side by side; times are wall clock.

    python benchmarks/scaling.py [--N 50 100 200 400] [--repeats 1] [--expand-max 200]

Writes ``benchmarks/results/scaling.json`` and ``docs/figures/scaling.png``.
"""

from __future__ import annotations

import argparse
import json
import time

from meta import RESULTS, ROOT, finish, header

from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.solvers import collocation as colloc

PROBLEMS = ("straight_power", "circle_3p5")
FIGURE = ROOT / "docs" / "figures" / "scaling.png"


def point(problem, opts, N: int, expand: bool, repeats: int) -> dict:
    o = opts.model_copy(update={"intervals": N, "warm_up": (), "build": "local"})
    row = {"N": N}
    for _ in range(repeats):
        colloc.CACHE.clear()
        r = colloc.solve(problem, o)
        s = r.stats
        if "build_s" not in row or s["build_time_s"] + s["solve_time_s"] < row["build_s"] + row["solve_s"]:
            row.update(
                build_s=s["build_time_s"],
                solve_s=s["solve_time_s"],
                iterations=s["iterations"],
                solve_per_iteration_s=s["solve_time_s"] / max(s["iterations"], 1),
                n_variables=s["n_variables"],
                n_constraints=s["n_constraints"],
                objective=r.metrics["objective"],
                ok=r.success,
                nlp_build=r.settings["nlp_build"],
            )
        if expand:
            colloc.CACHE.clear()
            t0 = time.perf_counter()
            colloc.CACHE.get_or_build(problem, o.model_copy(update={"build": "expand"}))
            row["build_expand_s"] = min(row.get("build_expand_s", 1e9), time.perf_counter() - t0)
    return row


def plot(out: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(out["problems"]), figsize=(5 * len(out["problems"]), 3.8), squeeze=False)
    for ax, (name, rows) in zip(axes[0], out["problems"].items()):
        N = [r["N"] for r in rows]
        ax.loglog(N, [r["build_s"] for r in rows], "o-", label="build (local)")
        ax.loglog(N, [r["solve_s"] for r in rows], "s-", label="IPOPT solve")
        ex = [(r["N"], r["build_expand_s"]) for r in rows if "build_expand_s" in r]
        if ex:
            ax.loglog(*zip(*ex), "^--", label="build (expand, former)")
        ax.set_title(f"{name} ({rows[0]['model']})")
        ax.set_xlabel("intervals N")
        ax.set_ylabel("wall time [s]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"collocation cost against N (shared 2-core machine, commit {out['commit']})", fontsize=9)
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, nargs="*", default=[50, 100, 200, 400])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--expand-max", type=int, default=200, help="largest N whose expand build is timed")
    ap.add_argument("--only", nargs="*", default=list(PROBLEMS))
    a = ap.parse_args()
    t0 = time.perf_counter()
    out = {**header(), "description": __doc__.split("\n\n")[0], "repeats": a.repeats, "problems": {}}
    for name in a.only:
        problem, cfg = load_problem(ROOT / "problems" / f"{name}.yaml")
        _, opts = solver_options(cfg, "collocation")
        rows = []
        for N in a.N:
            row = {**point(problem, opts, N, N <= a.expand_max, a.repeats), "model": problem.model.name}
            rows.append(row)
            print(
                f"{name:16s} N={N:4d}: build {row['build_s']:6.2f} s"
                + (f" (expand {row['build_expand_s']:6.2f} s)" if "build_expand_s" in row else "")
                + f", solve {row['solve_s']:7.2f} s, {row['iterations']} it, {row['n_variables']} vars",
                flush=True,
            )
        out["problems"][name] = rows
    finish(out, time.perf_counter() - t0)
    (RESULTS / "scaling.json").write_text(json.dumps(out, indent=2) + "\n")
    plot(out)
    print(f"wrote {(RESULTS / 'scaling.json').relative_to(ROOT)} and {FIGURE.relative_to(ROOT)}")


if __name__ == "__main__":
    main()

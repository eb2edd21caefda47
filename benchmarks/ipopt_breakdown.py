"""Where IPOPT's time goes: its linear solver (MUMPS), the NLP's functions, and the rest.

IPOPT's own timing statistics (``print_timing_statistics``), read from its output, for every
IPOPT call of:

* the circle problems at their files' settings (warm-up stages, then the final stage), with
  the derivatives in CasADi's virtual machine (``build: local``, what a process with an empty
  cache runs) and compiled (``build: codegen``, loaded from the disk cache, compiled first if
  it is not there: the compile counts in ``build_s``, not in IPOPT's time); and compiled with
  MUMPS' automatic ordering (``mumps_pivot_order`` 7, METIS here) where a file chooses another
  (``ordering: automatic``), side by side with the file's;
* the planar re-solves of ``benchmarks/peers.py`` (a changed target or bound, the same NLP):
  from the original guess (``resolve``) and from the first solution (``resolve_warm``), the
  min over ``--repeats`` of each, with the solve's replay and check times, with the derivatives
  compiled (``build: codegen``, as in ``peers.py``'s rows).

Each call's row: iterations, IPOPT's wall time (``OverallAlgorithm``), of which the primal-dual
linear systems (``PDSystemSolverTotal``: MUMPS' factorisations and back-solves) and the
function evaluations, per iteration, and ``without_linear_solver_s``: what the call would take
if the linear algebra cost nothing, the floor that a faster linear solver could reach.

    python benchmarks/ipopt_breakdown.py [--only NAME ...] [--repeats K]

Writes ``benchmarks/results/ipopt_breakdown.json``.
"""

from __future__ import annotations

import argparse
import json
import re
import tempfile
import time

from meta import RESULTS, ROOT, finish, header
from peers import CHANGE, changed

from sphere_opt.solvers.ipopt_interface import c_stdout

CIRCLES = ("circle_3p5", "circle_4p5_offpath", "circle_4p5_power")
PLANAR = tuple((name, N) for name in CHANGE for N in (70, 140))
LINE = re.compile(r"^\s*(\w[\w ]*?)\.+:\s+([\d.]+) \(sys:\s+([\d.]+) wall:\s+([\d.]+)\)")
ITERS = re.compile(r"^Number of Iterations\.+:\s+(\d+)")


def calls(text: str) -> list[dict]:
    """One row per IPOPT call in ``text`` (IPOPT's output with timing statistics)."""
    rows, cur = [], None
    for line in text.splitlines():
        m = ITERS.match(line)
        if m:
            cur = {"iterations": int(m.group(1))}
            rows.append(cur)
            continue
        m = LINE.match(line)
        if m and cur is not None:
            cur[m.group(1)] = float(m.group(4))  # wall
    out = []
    for r in rows:
        wall, lin, fe = r["OverallAlgorithm"], r["PDSystemSolverTotal"], r["Function Evaluations"]
        n = max(r["iterations"], 1)
        out.append(
            {
                "iterations": r["iterations"],
                "ipopt_wall_s": wall,
                "linear_solver_s": lin,
                "function_evaluations_s": fe,
                "other_s": wall - lin - fe,
                "linear_solver_share": lin / wall if wall else None,
                "per_iteration_ms": {
                    "total": 1e3 * wall / n,
                    "linear_solver": 1e3 * lin / n,
                    "function_evaluations": 1e3 * fe / n,
                },
                "without_linear_solver_s": wall - lin,
            }
        )
    return out


def timed_solve(problem, opts, guess=None):
    """(result, IPOPT calls) of one collocation solve with IPOPT's timing statistics."""
    from sphere_opt.solvers import collocation as colloc

    with tempfile.NamedTemporaryFile("r", suffix=".log") as log:
        with c_stdout(log.name):
            r = colloc.solve(problem, opts, guess=guess)
        return r, calls(open(log.name).read())


def with_timing(opts, build: str = "local", extra: dict | None = None):
    """The options with IPOPT printing its timing statistics (warm-up stages too), and
    ``extra`` IPOPT options."""
    ip = {"print_level": 3, "print_timing_statistics": "yes", **(extra or {})}
    # a stage's ipopt replaces the file's (Options.stage), so the timing options go into both
    wu = tuple({**s, "ipopt": {**s.get("ipopt", opts.ipopt), **ip}} for s in opts.warm_up)
    return opts.model_copy(update={"ipopt": {**opts.ipopt, **ip}, "warm_up": wu, "build": build})


def file_problem(name: str):
    """(problem, collocation options) of ``problems/<name>.yaml``."""
    from sphere_opt.io.config import load_problem, solver_options

    problem, cfg = load_problem(ROOT / "problems" / f"{name}.yaml")
    return problem, solver_options(cfg, "collocation")[1]


def circle(name: str, problem, opts, build: str, ordering: str = "file") -> dict:
    """One circle solve's row: ``build`` of the NLP, and the file's MUMPS ordering or the
    automatic one (``ordering``)."""
    from sphere_opt.solvers import collocation as colloc
    from sphere_opt.studies.compare import phase_times

    colloc.CACHE.clear()
    extra = {"mumps_pivot_order": 7} if ordering == "automatic" else None
    r, ipopt = timed_solve(problem, with_timing(opts, build, extra))
    n = opts.resolved(problem).intervals  # a file without one: from the horizon
    names = [f"warm-up {k + 1} (N = {s.get('intervals', n)})" for k, s in enumerate(opts.warm_up)]
    for row, stage in zip(ipopt, names + [f"final (N = {n})"]):
        row["stage"] = stage
    s = r.stats
    return {
        "problem": name,
        "build": build,
        "ordering": ordering,
        "nlp_build": r.settings["nlp_build"],
        "mumps_pivot_order": opts.ipopt.get("mumps_pivot_order", 7) if ordering == "file" else 7,
        "success": r.success,
        "objective": r.metrics["objective"],
        "calls": ipopt,
        "build_s": phase_times(r)["build_s"],  # summed over the warm-up stages
        "ipopt_s": sum(c["ipopt_wall_s"] for c in ipopt),
        "linear_solver_s": sum(c["linear_solver_s"] for c in ipopt),
        "without_linear_solver_s": sum(c["without_linear_solver_s"] for c in ipopt),
        "wall_s": s["wall_time_s"],
    }


def planar(name: str, N: int, repeats: int) -> dict:
    problem, opts = file_problem(name)
    opts = with_timing(opts.model_copy(update={"intervals": N}), "codegen")  # compiled first if not cached
    r1, _ = timed_solve(problem, opts)
    p2 = changed(problem, name)
    row = {"problem": name, "N": N, "change": CHANGE[name]}
    for kind, guess in (("resolve", None), ("resolve_warm", r1)):
        best = None
        for _ in range(repeats):
            r, (ipopt,) = timed_solve(p2, opts, guess)
            s = r.stats
            cand = {
                **ipopt,
                "success": r.success,
                "objective": r.metrics["objective"],
                "solve_wall_s": s["wall_time_s"],
                "replay_s": s["replay_time_s"],
                "check_s": s["check_time_s"],
                "setup_s": s["setup_time_s"],
            }
            cand["floor_s"] = cand["solve_wall_s"] - cand["linear_solver_s"]
            if best is None or cand["solve_wall_s"] < best["solve_wall_s"]:
                best = cand
        row[kind] = best
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", default=None, help="problem names (default: all)")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    t0 = time.perf_counter()
    out = {**header(), "description": __doc__.split("\n\n")[0], "repeats": a.repeats, "circles": [], "planar": []}
    for name in CIRCLES:
        if a.only is not None and name not in a.only:
            continue
        problem, opts = file_problem(name)
        runs = [("local", "file"), ("codegen", "file")]
        if "mumps_pivot_order" in opts.ipopt:  # the file chose an ordering: the automatic one beside it
            runs.append(("codegen", "automatic"))
        for build, ordering in runs:
            row = circle(name, problem, opts, build, ordering)
            out["circles"].append(row)
            print(
                f"{name:20s} {build:8s} {ordering:9s} IPOPT {row['ipopt_s']:6.2f} s, MUMPS "
                f"{row['linear_solver_s']:6.2f} s, without it {row['without_linear_solver_s']:6.2f} s  "
                f"{'ok' if row['success'] else 'FLAGGED'}",
                flush=True,
            )
    for name, N in PLANAR:
        if a.only is None or name in a.only:
            row = planar(name, N, a.repeats)
            out["planar"].append(row)
            for kind in ("resolve", "resolve_warm"):
                b = row[kind]
                print(
                    f"{name:15s} N = {N:3d} {kind:12s} solve {b['solve_wall_s']:.3f} s: IPOPT {b['ipopt_wall_s']:.3f} s "
                    f"({b['iterations']} it, MUMPS {b['linear_solver_s']:.3f} s), replay {b['replay_s']:.3f} s; "
                    f"without MUMPS {b['floor_s']:.3f} s",
                    flush=True,
                )
    finish(out, time.perf_counter() - t0)
    path = RESULTS / "ipopt_breakdown.json"
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()

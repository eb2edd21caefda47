"""fatrop beside IPOPT on the collocation NLP (issue #30) -> benchmarks/results/fatrop.json.

Every problem file that collocation solves, with the file's own collocation settings, one NLP
solve each (no mesh refinement, no back-off rounds: the NLP solvers compared, not the rounds
around them), three contenders side by side in one run:

* ``ipopt``: IPOPT on the default layout (``nlpsol: ipopt``);
* ``ipopt_staged``: IPOPT on the stage-ordered NLP fatrop solves (``Structure.staged``);
* ``fatrop``: fatrop on it (``nlpsol: fatrop``).

Each is solved twice in this process: the first solve builds the NLP (``build_s``), the second
reuses it (``resolve_s``: setup, solve and replay; ``solve_s`` the NLP solver alone). The same
derivatives (``build``, default ``auto``: compiled where their library is cached) for all.
``--scaling`` adds time against N for one planar and one full problem. ``rockit_fatrop``: rockit
with fatrop on straight_power (N = 70) as the peer, or the error with which fatrop refuses it. Ratios only: the
machine is shared (its load is recorded). ``--only a,b`` runs some problems.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from meta import RESULTS, finish, header  # type: ignore[import-not-found]

from sphere_opt import load_problem, solve
from sphere_opt.solvers import collocation

ROOT = Path(__file__).resolve().parents[1]
CONTENDERS = {"ipopt": "ipopt", "ipopt_staged": "auto", "fatrop": "fatrop"}
BUILD = ["codegen"]  # compiled derivatives for every contender (--build)
SCALING = (("straight_power", (50, 100, 200, 400, 800)), ("circle_4p5_power", (50, 100, 200, 400, 800)))


def _row(problem, settings: dict, kind: str) -> dict:
    """Two solves of ``problem`` by contender ``kind`` with the file's settings changed by ``settings``."""
    opts = {**settings, "refine": 0, "back_off": 0, "nlpsol": CONTENDERS[kind], "build": BUILD[0]}
    out: dict = {}
    for rep in ("first", "second"):
        o = dict(opts)
        if kind == "ipopt_staged":  # the staged NLP under IPOPT: auto's fallback path, forced on every model
            o["nlpsol"] = "auto"
            collocation.CACHE.refused.setdefault(_structure(problem, o), "benchmark: IPOPT on the staged NLP")
        saved = collocation.AUTO_MODELS
        if kind == "ipopt_staged":
            collocation.AUTO_MODELS = (problem.model.name,)
        t0 = time.perf_counter()
        try:
            r = solve(problem, "collocation", o)
        except ValueError as e:
            return {"error": str(e)[:200]}
        finally:
            collocation.AUTO_MODELS = saved
        wall = time.perf_counter() - t0
        s = r.stats
        out[rep] = {
            "status": r.status.value if hasattr(r.status, "value") else str(r.status),
            "objective": s["nlp_objective"],
            "iterations": s["iterations"],
            "build_s": s["build_time_s"],
            "solve_s": s["solve_time_s"],
            "time_per_iteration_s": s["solve_time_s"] / max(1, s["iterations"]),
            "wall_s": wall,
            "message": r.message[:160],
        }
    return out


def _rockit_fatrop(N: int) -> dict:
    """rockit (``bench`` extra) with fatrop on straight_power as peers.py writes it (Radau collocation,
    path constraints at the integrator roots, like for like), and on multiple shooting: CasADi's
    fatrop with ``structure_detection: auto`` on rockit's NLP; the error when it refuses it."""
    import peers  # type: ignore[import-not-found]
    from rockit import MultipleShooting

    problem, _ = load_problem(ROOT / "problems" / "straight_power.yaml")
    out = {}
    for method in ("collocation", "multiple_shooting"):
        try:
            peer = peers.RootsRockit(problem, N)
            peer.ocp.solver("fatrop", {"expand": True, "structure_detection": "auto", "print_time": False})
            if method == "multiple_shooting":
                peer.ocp.method(MultipleShooting(N=N, M=1, intg="rk"))
            t0 = time.perf_counter()
            obj, it = peer.solve()
            t1 = time.perf_counter()
            obj2, it2 = peer.solve(target=5.5)
            out[method] = {
                "first_s": t1 - t0,
                "resolve_s": time.perf_counter() - t1,
                "objective": obj,
                "iterations": it,
            }
        except Exception as e:  # rockit or fatrop refusing the NLP: what the row records
            msg = str(e)
            out[method] = {"error": msg[msg.find("Fatrop:") :][:300] if "Fatrop:" in msg else msg[:300]}
    return out


def _structure(problem, o: dict):
    from sphere_opt.nlp.structure import structure_of
    from sphere_opt.solvers.collocation_options import Options

    op = Options(**{**problem.solver_options["collocation"].model_dump(), **o})
    return structure_of(
        problem,
        op.scheme,
        op.degree,
        op.intervals,
        op.dynamics_form(problem),
        op.build,
        op.ipopt_options(),
        op.xi_guard,
        op.check_points,
        staged=True,
    )


def plot(scaling: dict, path: Path) -> None:
    """NLP solve time of the re-solve against N, IPOPT and fatrop, one line per problem."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for name, rows in scaling.items():
        for kind, style in (("ipopt", "o-"), ("fatrop", "s--")):
            pts = [(int(N), r[kind]["second"]["solve_s"]) for N, r in rows.items() if "second" in r.get(kind, {})]
            if pts:
                ax.loglog(*zip(*sorted(pts)), style, label=f"{name}: {kind}")
    ax.set_xlabel("intervals N [-]")
    ax.set_ylabel("NLP solve, re-solve [s]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="", help="comma-separated problem names")
    ap.add_argument("--scaling", action="store_true", help="also time against N")
    ap.add_argument("--scaling-only", default="", help="comma-separated problems of the N sweep, nothing else")
    ap.add_argument("--build", default="codegen", help="the derivatives of every contender (collocation.build)")
    ap.add_argument("--out", default=str(RESULTS / "fatrop.json"))
    a = ap.parse_args(argv)
    BUILD[0] = a.build
    t_start = time.perf_counter()
    res = {**header(), "seed": 0, "contenders": CONTENDERS, "problems": {}, "scaling": {}}
    res["build"] = a.build
    names = sorted(p.stem for p in (ROOT / "problems").glob("*.yaml"))
    if a.scaling_only:
        names = []
    elif a.only:
        names = [n for n in names if n in a.only.split(",")]
    for name in names:
        problem, _ = load_problem(ROOT / "problems" / f"{name}.yaml")
        if problem.law is not None:
            continue
        res["problems"][name] = {k: _row(problem, {}, k) for k in CONTENDERS}
        print(name, json.dumps(res["problems"][name])[:400], flush=True)
        Path(a.out).write_text(json.dumps(finish(dict(res), time.perf_counter() - t_start), indent=1))
    if not a.scaling_only:
        res["rockit_fatrop"] = _rockit_fatrop(70)
    if a.scaling or a.scaling_only:
        for name, Ns in SCALING:
            if a.scaling_only and name not in a.scaling_only.split(","):
                continue
            problem, _ = load_problem(ROOT / "problems" / f"{name}.yaml")
            res["scaling"][name] = {
                str(N): {k: _row(problem, {"intervals": N, "warm_up": ()}, k) for k in ("ipopt", "fatrop")} for N in Ns
            }
            Path(a.out).write_text(json.dumps(finish(dict(res), time.perf_counter() - t_start), indent=1))
        plot(res["scaling"], ROOT / "docs" / "figures" / "fatrop_scaling.png")
    Path(a.out).write_text(json.dumps(finish(res, time.perf_counter() - t_start), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

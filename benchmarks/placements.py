"""Which placements of the circle the paper's torque bounds 0 <= tau <= 6 N m can follow.

    python benchmarks/placements.py --fine-only           # circle_3p5_paper, every placement
    python benchmarks/placements.py --problems circle_4p5_offpath_paper --fine-only

Under 0 <= tau1, tau2 <= 6 N m the signs of the torques fix the direction in which the robot can
set off and the side to which it can turn, so of the placements of a circle through the start
(centre side, direction of travel) some may be out of reach. The proof is collocation itself
under those bounds, replayed: for each placement a coarse solve (``--coarse`` intervals, its
replay not judged) warm-starts the problem file's own collocation mesh, whose CVODES replay is
then judged as every collocation result is (``success``: IPOPT converged and the replay agrees).
``--fine-only`` solves with the file's own collocation options alone (``circle_3p5_paper``'s
warm-up stage solves the placement under the base's |tau| <= 6 first, a continuation in the
bounds); ``--collocation '{"regularization": 0.05}'`` tries a placement again with changed
options; each (placement, changes) pair is recorded. Each problem's ``torque_signs`` record
where constant torques of the signs 0 <= tau allows take the robot from rest (CVODES, 10 s).

For ``circle_3p5_paper`` the placements are the circles of radius 3.5 m through the origin with
the centre on either axis and on the ray of the paper's printed, garbled centre (-2, 2.5),
travelled either way. For the circles of Example 2 the paper gives the centre, (2, -2), so only
the direction varies. Every placement tried and its outcome go to
``benchmarks/results/placements.json`` (with commit, versions and wall times); a rerun with
``--problems`` keeps the other problems' stored records.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from sphere_opt.core.provenance import provenance
from sphere_opt.core.torques import Constant, ControlLaw
from sphere_opt.dynamics.simulate import simulate_cvodes
from sphere_opt.io.config import build_problem, problem_data, solver_options
from sphere_opt.io.result import atomic_write
from sphere_opt.io.schema import ProblemCfg
from sphere_opt.solvers import solve

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "placements.json"


def placements(name: str, data: dict) -> list[dict]:
    """The placements to try: path changes (centre, direction) with a label."""
    r = float(data["path"]["radius"])
    dirs = ("ccw", "cw")
    if name.startswith("circle_3p5"):
        garbled = np.array([-2.0, 2.5]) * r / np.hypot(-2.0, 2.5)
        centres = {
            "+y": (0.0, r),
            "-y": (0.0, -r),
            "+x": (r, 0.0),
            "-x": (-r, 0.0),
            "printed (-2, 2.5) ray": (round(float(garbled[0]), 4), round(float(garbled[1]), 4)),
        }
        tried = [
            {"label": f"centre {k} {d}", "center": list(c), "direction": d} for k, c in centres.items() for d in dirs
        ]
        # first those that set off into the quadrant (-x, +y) that tau1, tau2 >= 0 push towards from
        # rest, turning right, the way tau2 >= 0 turns (the records' torque_signs)
        return sorted(
            tried, key=lambda p: (not _into_push_quadrant(p["center"], p["direction"]), p["direction"] != "cw")
        )
    return [
        {"label": f"centre {tuple(data['path']['center'])} {d}", "center": list(data["path"]["center"]), "direction": d}
        for d in dirs
    ]


def _tangent(center, direction: str) -> np.ndarray:
    """The unit direction of travel at the start (the origin) on a circle through it, (2,)."""
    c = np.asarray(center, dtype=float)
    return (1.0 if direction == "ccw" else -1.0) * np.array([c[1], -c[0]]) / np.hypot(*c)


def _into_push_quadrant(center, direction: str) -> bool:
    """Whether the start heads into x <= 0, y >= 0."""
    t = _tangent(center, direction)
    return t[0] <= 1e-9 and t[1] >= -1e-9


def set_off(center, direction: str, radius: float) -> str:
    """In words: the direction of travel at the start (the origin) and the side of the turn."""
    c = np.asarray(center, dtype=float)
    s = 1.0 if direction == "ccw" else -1.0
    turn = f"turning {'left' if s > 0 else 'right'} ({direction})"
    off = float(np.hypot(*c)) - radius
    if abs(off) > 1e-6:
        return f"starts {abs(off):.3g} m {'outside' if off > 0 else 'inside'} the circle, {turn}"
    tangent = _tangent(c, direction)  # d/dtheta of c + r e(theta) at the origin, signed
    return f"sets off along ({tangent[0]:+.2f}, {tangent[1]:+.2f}), {turn}"


def torque_signs(name: str, data: dict, T: float = 10.0) -> list[dict]:
    """The physical argument: from rest, constant torques of each sign pattern allowed by
    0 <= tau held for ``T`` [s] (CVODES): where the robot sets off and which way it turns.
    The heading is the direction of the centre's velocity [deg, from +x, counter-clockwise; at
    1 s in [0, 360), at T followed continuously from it]."""
    problem, _ = _placed(
        name,
        data,
        {"label": "as in the file", "center": data["path"]["center"], "direction": data["path"]["direction"]},
        None,
    )
    law = ControlLaw((Constant(), Constant()))
    out = []
    for tau in ((0.5, 0.0), (0.0, 0.5), (0.5, 0.2), (0.5, 0.5)):
        tr = simulate_cvodes(problem.model, law, np.array(tau), T, problem.x0, dt_out=0.1, rtol=1e-9, atol=1e-11)
        x, y = tr.report["x"], tr.report["y"]
        heading = np.degrees(np.unwrap(np.arctan2(np.gradient(y, tr.t), np.gradient(x, tr.t))))
        i1 = int(np.searchsorted(tr.t, 1.0))
        turn, h1 = heading[-1] - heading[i1], heading[i1] % 360.0
        out.append(
            {
                "tau": list(tau),
                "T": T,
                "heading_at_1s_deg": float(h1),
                "heading_at_T_deg": float(h1 + turn),
                "position_at_T": [float(x[-1]), float(y[-1])],
                "turn": "none" if abs(turn) < 0.5 else ("left (ccw)" if turn > 0 else "right (cw)"),
            }
        )
    return out


def _summary(res) -> dict:
    rep = res.replay_metrics or {}
    out = {
        "success": bool(res.success),
        "status": res.status,
        "message": res.message,
        "nlp_objective": res.metrics.get("objective"),
        "iterations": res.stats.get("iterations"),
        "build_time_s": res.stats.get("build_time_s"),
        "solve_time_s": res.stats.get("solve_time_s"),
        "wall_time_s": res.stats.get("wall_time_s"),
    }
    for k in (
        "max_path_error",
        "max_path_error_pct",
        "rms_path_error",
        "swept_angle",
        "join_time",
        "max_path_error_after_join",
        "peak_power1",
        "peak_power2",
        "constraint_violation",
        "objective",
    ):
        if rep.get(k) is not None:
            out[f"replayed_{k}"] = rep[k]
    if res.stats.get("warm_up"):  # the stages before the judged solve: changes, status, iterations
        out["warm_up"] = [
            {k: s.get(k) for k in ("changes", "status", "iterations", "solve_time_s")} for s in res.stats["warm_up"]
        ]
    if res.replay is not None:
        u = np.asarray(res.replay.u)
        out["replayed_tau_range"] = [[float(u[i].min()), float(u[i].max())] for i in range(u.shape[0])]
    return out


def _placed(name: str, data: dict, place: dict, changes: dict | None):
    """(problem, collocation options) of the file with the placement and the option changes."""
    d = {
        **data,
        "name": f"{name}[{place['label']}]",
        "path": {**data["path"], "center": place["center"], "direction": place["direction"]},
    }
    cfg = ProblemCfg.model_validate(d)
    _, opts = solver_options(cfg, "collocation")
    return build_problem(cfg, ROOT / "problems"), opts.model_copy(update=changes or {})


def _save(res, path: Path) -> None:
    """The NLP's motion and its CVODES replay (times [s], states, torques [N m]) as an .npz."""
    arrays = {
        "t": res.trajectory.t,
        "x": res.trajectory.x,
        "u": res.trajectory.u,
        "state_names": np.array(res.trajectory.model.state_names),
    }
    if res.replay is not None:
        arrays.update(replay_t=res.replay.t, replay_x=res.replay.x, replay_u=res.replay.u)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, **arrays)


def try_placement(
    name: str, data: dict, place: dict, coarse: int | None, say, changes: dict | None = None, save: Path | None = None
) -> dict:
    """Solve one placement (after a coarse solve, if ``coarse``) and judge its replay; with
    ``save``, the judged solve's motions go to ``save/<problem>_<label>.npz``."""
    problem, opts = _placed(name, data, place, changes)
    rec = {
        **place,
        "collocation_changes": changes or {},
        "start": (
            f"a coarse solve (N = {coarse}, no warm-up stages) from the path guess"
            if coarse
            else f"the path guess, through the file's warm-up stages {list(opts.warm_up)}"
        ),
    }
    guess = None
    if coarse:
        copts = opts.model_copy(update={"intervals": coarse, "warm_up": (), "check_points": 0, "max_iter": 1500})
        t0 = time.perf_counter()
        cres = solve(problem, "collocation", copts)
        rec["coarse"] = {"intervals": coarse, **_summary(cres), "total_s": time.perf_counter() - t0}
        say(
            f"  coarse N = {coarse}: {cres.status}, {cres.stats.get('iterations')} iterations, "
            f"{rec['coarse']['total_s']:.1f} s"
        )
        if cres.status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
            rec["fine"] = None
            rec["feasible"] = False
            rec["verdict"] = f"IPOPT found no feasible motion on the coarse mesh ({cres.status})"
            return rec
        guess, opts = cres, opts.model_copy(update={"warm_up": ()})
    t0 = time.perf_counter()
    res = solve(problem, "collocation", opts, guess=guess)
    rec["fine"] = {"intervals": opts.resolved(problem).intervals, **_summary(res), "total_s": time.perf_counter() - t0}
    rec["feasible"] = bool(res.success)
    if save is not None:
        _save(res, save / f"{name}_{place['label'].replace(' ', '_')}.npz")
    rec["verdict"] = (
        "feasible: IPOPT converged and the CVODES replay agrees"
        if res.success
        else f"not shown feasible: {res.message}"
    )
    say(f"  N = {rec['fine']['intervals']}: {res.message} ({rec['fine']['total_s']:.1f} s)")
    return rec


def _key(rec: dict) -> tuple:
    """What identifies a record: the placement and the changed options."""
    return rec["label"], json.dumps(rec.get("collocation_changes") or {}, sort_keys=True)


def _seconds(rec: dict) -> float:
    """A placement's own time: its recorded wall time, else its solves' totals."""
    return rec.get("wall_time_s") or sum((rec.get(k) or {}).get("total_s", 0.0) for k in ("coarse", "fine"))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", nargs="+", default=["circle_3p5_paper"])
    ap.add_argument("--coarse", type=int, default=40, help="intervals of the coarse warm-up solve")
    ap.add_argument("--fine-only", action="store_true", help="skip the coarse solve (use the file's own warm_up)")
    ap.add_argument("--only", nargs="+", help="only the placements whose label contains one of these")
    ap.add_argument(
        "--collocation",
        type=json.loads,
        default=None,
        help="changes to the file's collocation options, as JSON (recorded with the placement)",
    )
    ap.add_argument("--save", type=Path, help="folder for each judged solve's NLP motion and replay (.npz)")
    args = ap.parse_args()
    stored = json.loads(OUT.read_text()) if OUT.exists() else {"problems": {}}
    for name in args.problems:
        path = ROOT / "problems" / f"{name}.yaml"
        data = problem_data(path)
        data.pop("name", None)
        prev = stored["problems"].get(name, {})
        signs = torque_signs(name, data)
        recs = list(prev.get("placements", []))  # a rerun replaces the placements it tries, keeps the others
        for place in placements(name, data):
            if args.only and not any(s in place["label"] for s in args.only):
                continue
            t_place = time.perf_counter()
            print(
                f"== {name}: {place['label']} ({set_off(place['center'], place['direction'], data['path']['radius'])})",
                flush=True,
            )
            rec = try_placement(
                name,
                data,
                place,
                None if args.fine_only else args.coarse,
                lambda m: print(m, flush=True),
                args.collocation,
                args.save,
            )
            rec["wall_time_s"] = time.perf_counter() - t_place
            recs = [r for r in recs if _key(r) != _key(rec)] + [rec]
            for r in recs:  # derived from the placement, in words
                r["travel"] = set_off(r["center"], r["direction"], data["path"]["radius"])
            stored["problems"][name] = {
                "bounds_tau": data["bounds"]["tau"],
                "torque_signs": signs,
                "placements": recs,
                "wall_time_s": sum(_seconds(r) for r in recs),
                **provenance(),
            }
            # the total is the sum of every problem's own run, whichever run wrote it
            stored["wall_time_s"] = sum(p["wall_time_s"] for p in stored["problems"].values())
            atomic_write(OUT, json.dumps(stored, indent=1, default=float) + "\n")  # after every placement
    print(f"written {OUT}")  # the file's wall_time_s: the sum of every problem's placements
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

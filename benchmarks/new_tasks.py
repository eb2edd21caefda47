"""A user's own problems, first try: seeded tasks that no problem file resembles, solved with the
defaults only (no solver section), as a new user writes them.

Draws (``--seed``, default 0) over: point to point on the full 3-D model (rest to rest, or to a
speed), its least time under a power cap (free horizon), waypoints (polyline and spline, timed),
circles of several radii (once around, radial error); the planar models' point to point (rest to
rest or to a speed) and least time under a power cap. Each task is written as a problem file and
solved by ``python -m sphere_opt solve`` in a process of its own, with a time limit
(``--timeout``, 150 s): success on the first try means exit 0, the replay agreeing. A task the
solver proves infeasible is counted apart, not as a failure.

Usage: ``python benchmarks/new_tasks.py [--seed 0] [--n 6] [--only KIND ...] [--timeout 150]``;
writes ``benchmarks/results/new_tasks.json``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from meta import RESULTS, ROOT, finish, header


def _p2p_full(rng: np.random.Generator, to_speed: bool) -> dict:
    d, bearing = rng.uniform(1.0, 5.0), rng.uniform(0, 2 * np.pi)
    T = float(np.round(d / rng.uniform(0.25, 0.5) + 2.0, 1))
    x, y = d * np.cos(bearing), d * np.sin(bearing)
    term = {"x": round(x, 3), "y": round(y, 3)}
    if to_speed:
        s = rng.uniform(0.1, 0.4)
        term.update(vx=round(s * np.cos(bearing), 3), vy=round(s * np.sin(bearing), 3))
    else:
        term["v"] = 0.0  # as a user writes "at rest"
    return {"model": {"name": "full_3d"}, "horizon": {"T": T}, "terminal": term, "objective": {"effort": 1.0}}


def _least_time_full(rng: np.random.Generator) -> dict:
    d, bearing = rng.uniform(1.0, 4.0), rng.uniform(0, 2 * np.pi)
    return {
        "model": {"name": "full_3d"},
        "horizon": {"free": True, "T_min": 1.0, "T_max": float(round(4 * d + 10, 1))},
        "terminal": {"x": round(d * np.cos(bearing), 3), "y": round(d * np.sin(bearing), 3), "v": 0.0},
        "bounds": {"power_sum": float(round(rng.uniform(2.0, 6.0), 2))},
        "objective": {"final_time": 1.0},
    }


def _waypoints(rng: np.random.Generator, kind: str) -> dict:
    n = 4 if kind == "polyline" else 5
    pts, p, heading = [[0.0, 0.0]], np.zeros(2), rng.uniform(0, 2 * np.pi)
    for _ in range(n - 1):
        heading += rng.uniform(-0.8, 0.8)
        p = p + rng.uniform(1.5, 3.0) * np.array([np.cos(heading), np.sin(heading)])
        pts.append([round(float(p[0]), 3), round(float(p[1]), 3)])
    length = float(np.sum(np.hypot(*np.diff(np.array(pts), axis=0).T)))
    return {
        "model": {"name": "full_3d"},
        "horizon": {"T": float(round(length / rng.uniform(0.3, 0.5) + 2.0, 1))},
        "path": {"type": kind, "points": pts, "error": "reference", "sweep": False},
        "objective": {"path_error": 1.0, "path_measure": "rms"},
    }


def _circle(rng: np.random.Generator) -> dict:
    r = float(round(rng.uniform(1.5, 4.0), 2))
    return {
        "model": {"name": "full_3d"},
        "horizon": {"T": float(round(2 * np.pi * r / rng.uniform(0.5, 0.9), 1))},
        "path": {
            "type": "circle",
            "center": [0.0, r],
            "radius": r,
            "direction": str(rng.choice(["ccw", "cw"])),
            "laps": 1,
            "error": "radial",
            "sweep": True,
        },
        "objective": {"path_error": 1.0, "path_measure": "rms"},
    }


def _p2p_planar(rng: np.random.Generator, to_speed: bool) -> dict:
    d = float(round(rng.uniform(1.0, 6.0), 2))
    term = {"x": d, "v": float(round(rng.uniform(0.3, 1.2), 2)) if to_speed else 0.0}
    return {
        "model": {"name": str(rng.choice(["planar_exact", "planar_small_angle"]))},
        "horizon": {"T": float(round(d / rng.uniform(0.4, 0.8) + 1.0, 1))},
        "terminal": term,
        "objective": {"effort": 1.0},
    }


def _least_time_planar(rng: np.random.Generator) -> dict:
    d = float(round(rng.uniform(1.0, 6.0), 2))
    return {
        "model": {"name": str(rng.choice(["planar_exact", "planar_small_angle"]))},
        "horizon": {"free": True, "T_min": 1.0, "T_max": float(round(3 * d + 8, 1))},
        "terminal": {"x": d, "v": 0.0},
        "bounds": {"power": float(round(rng.uniform(3.0, 8.0), 2))},
        "objective": {"final_time": 1.0},
    }


KINDS = {
    "full_rest_to_rest": lambda rng: _p2p_full(rng, False),
    "full_to_a_speed": lambda rng: _p2p_full(rng, True),
    "full_least_time": _least_time_full,
    "full_polyline": lambda rng: _waypoints(rng, "polyline"),
    "full_spline": lambda rng: _waypoints(rng, "spline"),
    "full_circle": _circle,
    "planar_rest_to_rest": lambda rng: _p2p_planar(rng, False),
    "planar_to_a_speed": lambda rng: _p2p_planar(rng, True),
    "planar_least_time": _least_time_planar,
}


def tasks(seed: int, n: int, only: list[str] | None = None) -> list[tuple[str, dict]]:
    """``n`` tasks of each kind (or of the kinds named), each a problem file's data."""
    rng = np.random.default_rng(seed)
    out = []
    for kind, draw in KINDS.items():
        for k in range(n):
            data = {"kind": "optimize", "description": f"new task {kind} {k}", **draw(rng)}
            data = json.loads(json.dumps(data, default=float))  # numpy numbers as plain ones, for YAML
            if not only or kind in only:
                out.append((f"{kind}_{k}", data))
    return out


def run(name: str, data: dict, folder: Path, timeout: float) -> dict:
    f = folder / f"{name}.yaml"
    f.write_text(yaml.safe_dump(data, sort_keys=False))
    out = folder / name
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "sphere_opt", "solve", str(f), "--out", str(out), "--quiet", "--no-figures"],
            capture_output=True,
            text=True,
            timeout=timeout,
            cwd=ROOT,
        )
        rc, err = proc.returncode, proc.stderr.strip().splitlines()
    except subprocess.TimeoutExpired:
        rc, err = None, [f"timed out after {timeout:g} s"]
    wall = time.perf_counter() - t0
    row = {"task": name, "problem": data, "exit": rc, "wall_time_s": wall, "error": err[-1] if err else ""}
    res = out / "result.json"
    if res.exists():
        d = json.loads(res.read_text())
        rm = (d.get("replay") or {}).get("metrics") or {}
        row.update(
            status=d["status"],
            message=d["message"],
            success=d["success"],
            iterations=d["stats"].get("iterations_total", d["stats"].get("iterations")),
            objective_replayed=rm.get("objective"),
            boundary_error=rm.get("boundary_error"),
        )
    else:
        row.update(status="timeout" if rc is None else "error", success=False)
    return row


def summary(rows: list[dict]) -> dict:
    infeasible = [r for r in rows if r.get("status") == "infeasible"]
    judged = [r for r in rows if r.get("status") != "infeasible"]
    ok = [r for r in judged if r.get("success")]
    by_kind: dict[str, list[int]] = {}
    for r in judged:
        k = r["task"].rsplit("_", 1)[0]
        by_kind.setdefault(k, [0, 0])
        by_kind[k][0] += bool(r.get("success"))
        by_kind[k][1] += 1
    return {
        "tasks": len(rows),
        "proven_infeasible": len(infeasible),
        "succeeded": len(ok),
        "success_rate": len(ok) / len(judged) if judged else None,
        "median_wall_time_s": statistics.median(r["wall_time_s"] for r in rows) if rows else None,
        "by_kind": {k: f"{a} of {b}" for k, (a, b) in by_kind.items()},
        "failures": {r["task"]: r.get("message") or r.get("error") for r in judged if not r.get("success")},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--n", type=int, default=5, help="tasks per kind (9 kinds)")
    ap.add_argument("--only", nargs="*", choices=sorted(KINDS), help="only these kinds")
    ap.add_argument("--timeout", type=float, default=150.0, help="time limit per task [s]")
    ap.add_argument("--out", default=str(RESULTS / "new_tasks.json"))
    a = ap.parse_args()
    t0 = time.perf_counter()
    out = {**header(), "seed": a.seed, "n_per_kind": a.n, "timeout_s": a.timeout, "rows": []}
    with tempfile.TemporaryDirectory() as tmp:
        for name, data in tasks(a.seed, a.n, a.only):
            row = run(name, data, Path(tmp), a.timeout)
            out["rows"].append(row)
            print(
                f"{name:26s} {row['status']:18s} {row['wall_time_s']:6.1f} s  {row.get('message') or row['error']}",
                flush=True,
            )
    out["summary"] = summary(out["rows"])
    finish(out, time.perf_counter() - t0)
    Path(a.out).write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out["summary"], indent=1))


if __name__ == "__main__":
    main()

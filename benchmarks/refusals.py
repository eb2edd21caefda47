"""Refusals: how long the command line takes to refuse bad input (exit 2), over a corpus.

The corpus: every problem file of ``tests/bad_configs/`` whose first line expects exit 2 (solved
with ``solve``), the same files through ``validate``, and bad command lines (a negative seed,
``--jobs 0``, an unknown solver, a damaged result folder given to ``plot``, ``animate`` and
``--guess``, ``compare`` into a non-empty folder). Each is one ``python -m sphere_opt`` process,
timed from its start to its exit, imports included: what a user waits for. A refusal that does
not exit 2 is reported, not timed.

``--reference PATH`` also times a second source tree (e.g. a worktree of main) on the same corpus,
each refusal run by both in turn, and reports the ratio of the medians (the machine is shared:
only side-by-side ratios compare).

Each refusal's wall time and its process's CPU time (user + system: on a loaded machine the wall
time is mostly waiting for a core) are recorded.

Usage: ``python benchmarks/refusals.py [--reference /work/main [--reference-every K]] [--only N]``; writes
``benchmarks/results/refusals.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from meta import RESULTS, ROOT, finish, header

BAD = ROOT / "tests" / "bad_configs"
PROBLEM = ROOT / "problems" / "straight_power.yaml"


def corpus(tmp: Path) -> list[tuple[str, list[str]]]:
    """(name, argv after ``python -m sphere_opt``) of every refusal; ``tmp`` holds their folders."""
    out = []
    for f in sorted(BAD.glob("*.yaml")):
        if f.read_bytes().startswith(b"# expect 2"):
            out.append((f"solve {f.name}", ["solve", str(f), "--out", str(tmp / f.stem), "--quiet", "--no-figures"]))
    for f in sorted(BAD.glob("*.yaml"))[::4]:  # validate stops at the same checks: a quarter of them
        if f.read_bytes().startswith(b"# expect 2"):
            out.append((f"validate {f.name}", ["validate", str(f)]))
    damaged = tmp / "damaged"
    damaged.mkdir()
    (damaged / "result.json").write_text("42")
    (damaged / "trajectory.csv").write_text("t,x\n")
    busy = tmp / "busy"
    busy.mkdir()
    (busy / "file").write_text("x")
    p = str(PROBLEM)
    out += [
        ("solve --seed -1", ["solve", p, "--seed", "-1", "--out", str(tmp / "s1")]),
        ("solve --jobs 0", ["solve", p, "--jobs", "0", "--out", str(tmp / "s2")]),
        ("solve --solver nope", ["solve", p, "--solver", "nope", "--out", str(tmp / "s3")]),
        ("solve --set bad key", ["solve", p, "--set", "collocation.nope=1", "--out", str(tmp / "s4")]),
        ("solve into a non-empty folder", ["solve", p, "--out", str(busy)]),
        ("solve --guess damaged", ["solve", p, "--guess", str(damaged), "--out", str(tmp / "s5")]),
        ("plot damaged", ["plot", str(damaged)]),
        ("animate damaged", ["animate", str(damaged)]),
        ("compare into a non-empty folder", ["compare", p, "--out", str(busy)]),
        ("compare --solvers nope", ["compare", p, "--solvers", "nope", "--out", str(tmp / "c1")]),
    ]
    return out


def run_one(tree: Path, argv: list[str], cwd: Path) -> tuple[int, float, float, list[str]]:
    """(exit status, wall time [s], CPU time of the process [s], its last stderr line)."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    t0 = time.perf_counter()
    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(
            [sys.executable, "-m", "sphere_opt", *argv], stdout=subprocess.DEVNULL, stderr=err, env=env, cwd=cwd
        )
        _, status, usage = os.wait4(proc.pid, 0)  # the child's own CPU time: less inflated by the load than wall
        proc.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - t0
        err.seek(0)
        last = err.read().strip().splitlines()[-1:]
    return proc.returncode, wall, usage.ru_utime + usage.ru_stime, last


def summary(ts: list[float], cs: list[float]) -> dict:
    if not ts:
        return {}
    return {
        "median_s": statistics.median(ts),
        "max_s": max(ts),
        "cpu_median_s": statistics.median(cs),
        "cpu_max_s": max(cs),
        "n": len(ts),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reference", type=Path, help="a second source tree timed side by side")
    ap.add_argument("--only", type=int, help="the first N refusals only (a quick look)")
    ap.add_argument("--reference-every", type=int, default=1, help="time the reference on every k-th refusal only")
    args = ap.parse_args()
    t_wall = time.perf_counter()
    out = header()
    trees = {"this": ROOT, **({"reference": args.reference.resolve()} if args.reference else {})}
    times: dict[str, list[float]] = {k: [] for k in trees}
    cpu: dict[str, list[float]] = {k: [] for k in trees}
    paired: list[tuple[float, float]] = []  # (this, reference) wall times of the refusals both ran
    rows, wrong = [], []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        cases = corpus(tmp)[: args.only]
        for k, (name, argv) in enumerate(cases):
            row: dict = {"refusal": name}
            for label, tree in trees.items():
                if label == "reference" and k % args.reference_every:
                    continue
                rc, t, c, last = run_one(tree, argv, tmp)
                row[label] = {"exit": rc, "s": round(t, 3), "cpu_s": round(c, 3)}
                if rc == 2:
                    times[label].append(t)
                    cpu[label].append(c)
                elif label == "this":
                    wrong.append({"refusal": name, "exit": rc, "stderr": last})
            if row.get("reference", {}).get("exit") == 2 and row["this"]["exit"] == 2:
                paired.append((row["this"]["s"], row["reference"]["s"]))
            rows.append(row)
            print(name, {k: row[k] for k in trees if k in row}, flush=True)
    out["refusals"] = {label: summary(times[label], cpu[label]) for label in trees}
    if paired:  # side by side, the same refusals, each run by both in turn
        out["paired"] = {
            "n": len(paired),
            "ratio_of_medians": statistics.median(a for a, _ in paired) / statistics.median(b for _, b in paired),
        }
    out["slowest"] = sorted(rows, key=lambda r: -r["this"]["s"])[:5]
    out["not_exit_2"] = wrong
    out["rows"] = rows
    finish(out, time.perf_counter() - t_wall)
    (RESULTS / "refusals.json").write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps({k: out[k] for k in ("refusals", "paired", "not_exit_2") if k in out}, indent=1))


if __name__ == "__main__":
    main()

"""What every benchmark results file records: the commit, versions, machine and its load.

The machine this project is measured on is shared (2 cores, several jobs at once): absolute
times are noisy, so the benchmarks time their contenders side by side in one run and report
ratios; the load average at the start and the end of the run is recorded next to them.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path

from sphere_opt.core.provenance import git_commit, versions

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
# no background compile (``build: auto``, sphere_opt.dynamics.background) competes with a timed run
# for the CPUs or changes the cache between runs, unless a benchmark sets it on for what it measures
# (nlp_builds.py's auto runs)
os.environ.setdefault("SPHERE_OPT_BACKGROUND_COMPILE", "0")


def commit() -> str:
    """The checked-out commit, with ``+dirty`` when the tree has uncommitted changes other than
    results files (``benchmarks/results/``: a run of several benchmarks writes them in turn)."""
    return git_commit(ROOT, exclude=("benchmarks/results",)) or "unknown"


def timeit(fn: Callable[[], object], k: int) -> dict[str, float]:
    """Best and median wall time [s] of k calls of fn, and the best CPU time (all threads: the
    work's cost, which a loaded machine inflates less than the wall time)."""
    ts, cs = [], []
    for _ in range(k):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        ts.append(time.perf_counter() - t0)
        cs.append(time.process_time() - c0)
    return {"best": min(ts), "median": statistics.median(ts), "k": k, "cpu_best": min(cs)}


def header() -> dict:
    """commit, versions, machine and load average: the head of a results file."""
    return {
        "commit": commit(),
        "versions": versions(),
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "load_start": os.getloadavg()},
    }


def finish(out: dict, t_wall: float) -> dict:
    """Add the run's wall time and the load average at its end."""
    out["wall_time_s"] = t_wall
    out["machine"]["load_end"] = os.getloadavg()
    return out

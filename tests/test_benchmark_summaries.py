"""The benchmarks page's lines (docs/benchmarks.md) mark a flagged run's numbers (benchmarks/summaries.py), on
hand-made results."""

from __future__ import annotations

import importlib.util
from pathlib import Path

SPEC = importlib.util.spec_from_file_location(
    "summaries", Path(__file__).resolve().parents[1] / "benchmarks" / "summaries.py"
)
summaries = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(summaries)


def test_ipopt_breakdown_marks_flagged_rows():
    circle = {
        "problem": "c",
        "build": "codegen",
        "ipopt_s": 10.0,
        "linear_solver_s": 8.0,
        "without_linear_solver_s": 2.0,
    }
    run = {"solve_wall_s": 0.12, "ipopt_wall_s": 0.1, "iterations": 13, "linear_solver_s": 0.06, "floor_s": 0.06}
    d = {
        "circles": [{**circle, "success": True}, {**circle, "problem": "d", "success": False}],
        "planar": [
            {"problem": "p", "N": 70, "resolve": {**run, "success": False}, "resolve_warm": {**run, "success": True}}
        ],
    }
    out = summaries.ipopt_breakdown(d)
    assert out["c (codegen build)"] == "IPOPT 10.0 s, MUMPS 80% of it; without MUMPS 2.0 s"
    assert out["d (codegen build)"].endswith(" (flagged)")
    assert out["p, N = 70, resolve"].endswith(" (flagged)")
    assert "flagged" not in out["p, N = 70, resolve warm"]


def test_nlp_builds_marks_flagged_builds():
    best = {"build_s": 0.1, "solve_s": 9.0, "iterations": 55}
    d = {
        "best": {"c/local": best, "c/codegen-warm": best},
        "rows": [
            {"problem": "c", "run": "local", "success": False},
            {"problem": "c", "run": "codegen-warm", "success": True},
        ],
    }
    line = summaries.nlp_builds(d)["c"]
    assert "local build 0.10 s + solve 9.0 s (55 iterations) (flagged)" in line
    assert line.endswith("codegen-warm build 0.10 s + solve 9.0 s (55 iterations)")

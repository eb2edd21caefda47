"""``benchmarks/paper_tables.py --check``'s comparison (:func:`check_results`), on the committed results
file and copies of it changed by hand: the re-run itself is CI's step (``.ci/run``)."""

from __future__ import annotations

import copy
import importlib.util
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))  # paper_tables imports its sibling summaries
SPEC = importlib.util.spec_from_file_location("paper_tables", ROOT / "benchmarks" / "paper_tables.py")
paper_tables = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(paper_tables)
sys.path.pop(0)

STORED = json.loads((ROOT / "benchmarks" / "results" / "paper_tables.json").read_text())


def _rerun(stored: dict) -> tuple[dict, dict]:
    """What --check's re-run would give if it reproduced the file: its fast rows and direct records."""
    keep = paper_tables.CHECK_SOLVERS
    runs = {
        n: {**stored["runs"][n], "rows": [r for r in stored["runs"][n]["rows"] if r["solver"] in keep]}
        for n in paper_tables.CHECK_PROBLEMS
    }
    return copy.deepcopy(runs), copy.deepcopy(stored["direct"])


def _row(runs: dict, name: str, solver: str) -> dict:
    return next(r for r in runs[name]["rows"] if r["solver"] == solver)


def test_the_file_agrees_with_itself():
    runs, direct = _rerun(STORED)
    assert sum(len(c["rows"]) for c in runs.values()) == 8 and len(direct) == 2
    assert paper_tables.check_results(STORED, runs, direct) == []


def test_a_change_within_the_tolerance_passes_and_beyond_it_fails_naming_row_and_numbers():
    runs, direct = _rerun(STORED)
    row = _row(runs, "straight_power", "collocation")
    row["objective"] *= 1 + 2e-7  # plan: 1e-6
    row["metrics_replayed"]["peak_power"] *= 1 + 5e-6  # replay: 1e-5
    assert paper_tables.check_results(STORED, runs, direct) == []
    row["objective"] *= 1 + 1e-5
    row["metrics_replayed"]["peak_power"] *= 1 + 1e-4
    bad = paper_tables.check_results(STORED, runs, direct)
    assert len(bad) == 2 and all(b.startswith("straight_power collocation: ") for b in bad)
    assert "objective: " in bad[0] and "in the file" in bad[0] and "metrics_replayed.peak_power" in bad[1]


def test_a_status_a_missing_row_and_a_direct_figure_fail():
    runs, direct = _rerun(STORED)
    _row(runs, "straight_time", "polynomial")["status"] = "replay_disagrees"
    runs["straight_time_exact"]["rows"].append({"solver": "new_solver", "success": True})
    direct["paper_fig4_forward:simulate"]["metrics"]["final_position"][0] += 1e-3
    bad = paper_tables.check_results(STORED, runs, direct)
    assert any(b.startswith("straight_time polynomial: status: 'replay_disagrees' now") for b in bad)
    assert "straight_time_exact new_solver: not in the results file" in bad
    assert any(b.startswith("paper_fig4_forward:simulate: metrics.final_position") for b in bad)
    assert len(bad) == 3

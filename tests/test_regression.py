"""The README's headline numbers cannot drift: each solver cell of the results table is pinned,
with a tolerance, in the readable golden file ``tests/golden/results_table.json``.

The fast test checks the committed ``benchmarks/results/paper_tables.json`` (from which the
README table is generated) against the golden; the slow tests recompute the cells that take
seconds (collocation, and the GA at the paper's budget, on the straight line; collocation on
``circle_3p5``) with the options ``compare`` uses.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.solvers import solve
from sphere_opt.solvers.ga import PAPER_BUDGET, ga_budget

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = json.loads((ROOT / "tests" / "golden" / "results_table.json").read_text())["numbers"]
STORED = ROOT / "benchmarks" / "results" / "paper_tables.json"


def _close(value, g) -> bool:
    return value is not None and abs(value - g["value"]) <= g["atol"] + g["rtol"] * abs(g["value"])


def test_committed_results_match_the_golden():
    runs = json.loads(STORED.read_text())["runs"]
    bad = []
    for g in GOLDEN:
        row = next((r for r in runs[g["problem"]]["rows"] if r["solver"] == g["solver"]), None)
        value = (row.get("metrics_replayed") or {}).get(g["metric"]) if row else None
        if row is None or bool(row.get("success")) != g["success"] or (g["value"] is not None and not _close(value, g)):
            bad.append(
                f"{g['row']} / {g['column']}: {value} (success {row and row.get('success')}), golden {g['value']} "
                f"(success {g['success']})"
            )
    assert not bad, "\n".join(bad)


def test_golden_pins_every_column_of_the_headline_rows():
    rows = {g["row"] for g in GOLDEN}
    assert len(rows) >= 10 and {"collocation", "GA (paper-faithful)"} <= {g["column"] for g in GOLDEN}
    assert all(g["atol"] > 0 and g["rtol"] >= 0 for g in GOLDEN)  # every tolerance has an absolute floor


CHEAP = [
    (g["problem"], g["solver"])
    for g in GOLDEN
    if (g["problem"].startswith("straight") and g["solver"] in ("collocation", "ga_paper", "polynomial"))
    or (g["problem"] == "circle_3p5" and g["solver"] == "collocation")
]


@pytest.mark.slow
@pytest.mark.parametrize("problem,solver", sorted(set(CHEAP)))
def test_headline_numbers_recomputed(problem, solver):
    prob, cfg = load_problem(ROOT / "problems" / f"{problem}.yaml")
    name = "ga" if solver.startswith("ga") else solver
    _, opts = solver_options(cfg, name)
    if solver == "ga_paper":
        opts = opts.model_copy(update={**ga_budget(PAPER_BUDGET, opts.n_runs), "seed": 1})
    res = solve(prob, name, opts)
    rep = res.replay_metrics
    for g in (g for g in GOLDEN if (g["problem"], g["solver"]) == (problem, solver)):
        assert res.success == g["success"], res.message
        if g["value"] is not None:
            assert _close(rep[g["metric"]], g), (g["row"], rep[g["metric"]], g["value"])

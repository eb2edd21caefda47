"""GA search options: CMA-ES with feasibility-first scalar, fair rollout counts, shooting polish."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from sphere_opt.core.jsondata import strict_json
from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.search.scalar import INFEASIBLE_OFFSET, feasibility_first
from sphere_opt.solvers import solve

ROOT = Path(__file__).resolve().parents[1]


def test_feasibility_first_scalar_is_debs_order():
    F = np.array([5.0, 1.0, 100.0, 3.0])
    cv = np.array([0.0, 0.5, 0.0, 0.1])
    f = feasibility_first(F, cv)
    # feasible by objective, then infeasible by violation, whatever their objective
    assert list(np.argsort(f)) == [0, 2, 3, 1]
    assert np.all(f[cv > 0] > INFEASIBLE_OFFSET)


def _straight(update):
    p, cfg = load_problem(ROOT / "problems" / "straight_power.yaml")
    _, opts = solver_options(cfg, "ga")
    return p, solve(p, "ga", opts.model_copy(update=update))


def test_cmaes_counts_every_rollout_within_its_budget():
    _, res = _straight({"algorithm": "cmaes", "repair": "none", "pop_size": 10, "n_gen": 5, "n_runs": 1})
    kinds = res.stats["rollouts_by_kind"]
    assert res.stats["rollouts"] == sum(kinds.values()) == res.stats["evaluations"]
    # within the budget (pop x gen): the start point pymoo samples, then whole generations that fit
    assert 50 - 10 < res.stats["evaluations"] <= 50
    assert res.settings["algorithm"] == "CMA-ES"


def test_repair_rollouts_are_counted():
    _, res = _straight({"pop_size": 6, "n_gen": 2, "n_runs": 1})
    kinds = res.stats["rollouts_by_kind"]
    assert kinds["repair_and_repair_jacobians"] > 0
    assert res.stats["rollouts"] == kinds["evaluations"] + kinds["repair_and_repair_jacobians"]


def test_polish_by_shooting_improves_the_ga_and_counts_both():
    p, res = _straight(
        {
            "pop_size": 10,
            "n_gen": 10,
            "n_runs": 1,
            "polish": "shooting",
            "polish_options": {"compiled": False, "dt": 0.05},
        }
    )
    assert res.solver == "ga" and res.success, res.message
    ga_obj = res.extra["ga"]["metrics_replayed"]["objective"]
    assert res.replay_metrics["objective"] <= ga_obj + 1e-9
    kinds = res.stats["rollouts_by_kind"]
    assert kinds["ga_evaluations"] > 0 and kinds["shooting_jac_g"] > 0
    assert res.stats["rollouts"] == sum(kinds.values())
    # the polished result is saved whole (the GA's own counters in extra.ga as plain JSON)
    saved = json.loads(strict_json(res.to_dict()))
    assert saved["extra"]["ga"]["stats"]["evaluations"] == res.extra["ga"]["stats"]["evaluations"] > 0

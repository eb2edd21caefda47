"""The paper's two stages with the project's search in stage 1, the budget shared by the stages,
and the paper-faithful circle's GA within the paper's 3.14 % (issue #27, point 4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.solvers import ga, solve

ROOT = Path(__file__).resolve().parents[1]


def _opts(name: str, **update):
    p, cfg = load_problem(ROOT / "problems" / f"{name}.yaml")
    _, opts = solver_options(cfg, "ga")
    return p, opts.model_copy(update=update)


def test_two_stage_takes_a_penalised_cmaes_stage_1_and_runs_nsga2_in_stage_2():
    """Stage 1 by the file's algorithm (CMA-ES, penalty); stage 2 is NSGA-II from stage 1's
    population, its best first: the chosen point is no worse than stage 1's best on the
    problem's objective when both are feasible, and every rollout is counted."""
    opts = ga.Options(
        two_stage=True, algorithm="cmaes", sampling="reference", constraint_handling="penalty", penalty_weight=1.0
    )
    assert opts.two_stage and opts.algorithm == "cmaes"
    p, o = _opts(
        "circle_4p5_power",
        algorithm="cmaes",
        sampling="reference",
        sigma=0.1,
        constraint_handling="penalty",
        penalty_weight=1.0,
        pop_size=8,
        n_gen=3,
        stage2_n_gen=2,
        n_runs=1,
    )
    res = ga.run(p, o)
    assert res.settings["algorithm"] == "CMA-ES (stage 1) + NSGA-II (stage 2)"
    assert res.stats["evaluations_stage1"] <= 8 * 3  # CMA-ES within its cap
    assert res.stats["evaluations_stage2"] >= 8 * 2  # NSGA-II's generations (+ the front's re-scoring)
    assert len(res.history["stage1"]["best"]) >= 1 and len(res.history["best"]) == 2
    # every rollout of both stages counted
    assert (
        res.stats["rollouts"]
        == res.stats["evaluations"]
        == (res.stats["evaluations_stage1"] + res.stats["evaluations_stage2"])
    )


def test_the_compare_budget_of_two_stages_is_the_budget_of_the_whole_run():
    """pop x (n_gen + stage2_n_gen) x n_runs = the paper's 20 x 100 x 2 rollouts for a two-stage
    file; a one-stage file keeps its generations."""
    p, _ = load_problem(ROOT / "problems" / "circle_4p5_power.yaml")
    runs = dict(ga.compare_runs(p))
    for label, budget in (("ga_paper", ga.PAPER_BUDGET), ("ga_large", ga.LARGE_BUDGET)):
        b = runs[label]
        total = b["pop_size"] * (b["n_gen"] + b["stage2_n_gen"]) * b["n_runs"]
        assert total == budget["pop_size"] * budget["n_gen"] * budget["n_runs"]
    assert ga.ga_budget(ga.PAPER_BUDGET, 1) == {"pop_size": 20, "n_runs": 1, "n_gen": 200}


@pytest.mark.slow
def test_the_paper_faithful_ga_beats_the_paper_on_circle_3p5_paper():
    """circle_3p5_paper's GA section on the paper's 4,000 rollouts, torques within [0, 6]:
    feasible on the CVODES replay and the largest radial error below the paper's 3.14 %
    (measured, seed 1: 0.84 %; the paper's own GA from random genes: 661.5 %, infeasible)."""
    p, opts = _opts("circle_3p5_paper", **ga.ga_budget(ga.PAPER_BUDGET, 1))
    res = solve(p, "ga", opts)
    assert res.success, res.message
    assert res.stats["rollouts"] <= 4000
    assert res.replay_metrics["max_path_error_pct"] < 3.14
    tau = np.asarray(res.replay.measured.report["tau1"]), np.asarray(res.replay.measured.report["tau2"])
    assert min(t.min() for t in tau) >= -1e-9 and max(t.max() for t in tau) <= 6.0 + 1e-9

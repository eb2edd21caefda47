"""A result is a success only when its replay keeps every promise of the plan: a plan that sits
on its power cap, met at the collocation points, is crossed between them by the open-loop replay;
the solver then plans with a margin, and the replay lands inside."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sphere_opt import load_problem, solve

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


@pytest.fixture(scope="module")
def straight_time():
    return load_problem(PROBLEMS / "straight_time.yaml")[0]


def test_a_plan_on_its_cap_whose_replay_crosses_it_is_no_success(straight_time):
    res = solve(straight_time, options={"back_off": 0})
    assert res.status == "replay_disagrees"
    breach = res.extra["replay_breaks"]["power"]
    assert breach > 1e-6 and "breaks power by" in res.message
    assert res.replay_metrics["peak_power"] == pytest.approx(straight_time.bounds.power + breach, rel=1e-9)


def test_planning_with_a_margin_keeps_the_cap_on_the_replay(straight_time):
    res = solve(straight_time)
    assert res.success, res.message
    cap = straight_time.bounds.power
    assert res.replay_metrics["peak_power"] <= cap + 1e-6  # the replay keeps the cap
    margin = res.extra["back_off_margins"]["power"]
    assert 0 < margin < 0.01 * cap and "planned with margins power" in res.message
    (round_,) = res.stats["back_off"]
    assert round_["status"] == "replay_disagrees" and round_["margins"] == {"power": margin}
    assert res.problem.bounds.power == cap  # judged under the problem's own cap
    assert res.extra["replay_breaks"] == {}  # no bound, cap or tolerance crossed (the BCs have their own tolerance)


def test_a_margin_as_large_as_the_cap_is_refused(straight_time):
    from sphere_opt.core.constraints import backed_off

    cap = straight_time.bounds.power
    assert backed_off(straight_time, {"power": 0.1}).bounds.power == pytest.approx(cap - 0.1)
    with pytest.raises(ValueError, match="leaves too little"):
        backed_off(straight_time, {"power": cap})


def test_a_ga_replay_keeps_its_caps_exactly_and_its_equalities_within_the_slack(straight_time):
    from sphere_opt.search.fitness import Constraints, FitnessSettings

    cons = Constraints(straight_time, FitnessSettings())
    eq = [k.startswith("bc:") for k in cons.keys]
    cap = cons.keys.index("power")
    G = np.full(len(cons.keys), -1.0)
    assert cons.kept(G, 0.05)
    G[eq.index(True)] = 0.04  # a boundary condition missed by 1.04 x its tolerance: within the slack
    assert cons.kept(G, 0.05)
    G[cap] = 0.001  # the power cap crossed by 0.1 %: a promise broken, whatever the slack
    assert not cons.kept(G, 0.05)


def test_an_interrupt_in_a_back_off_round_keeps_the_replayed_result_before_it(straight_time):
    seen: list[int] = []

    def stop_once_the_second_solve_starts(progress) -> bool:
        # IPOPT's iteration count starts again at 0 in the back-off round's solve
        seen.append(progress.iteration)
        return len(seen) > 1 and seen[-1] < seen[-2]

    res = solve(straight_time, callback=stop_once_the_second_solve_starts)
    assert res.status == "interrupted"
    assert res.replay is not None  # the first round's replayed plan, not the second's unreplayed iterate
    assert "the result before it" in res.message and "breaks power" in res.message

"""Shooting keeps the plan's promises on the replay: the torque and slew bounds, met on its RK4
grid, can be crossed between grid points by the spline; they are checked on the replay as
collocation's caps are (``replay_breaks``, one check for both), and shooting backs off as
collocation does (``widened``: twice the breach, the margins adding up)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from sphere_opt import load_problem
from sphere_opt.core.constraints import backed_off, replay_breaks, widened
from sphere_opt.core.motion import Motion
from sphere_opt.core.problem import Objective
from sphere_opt.solvers import shooting
from sphere_opt.solvers.shooting_start import hessian_of

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


@pytest.fixture(scope="module")
def straight_power():
    return load_problem(PROBLEMS / "straight_power.yaml")[0]


def test_torque_and_slew_bounds_back_off_and_a_pinned_side_stays(straight_power):
    p = backed_off(straight_power, {"tau": 0.1, "tau_rate": 0.5})
    assert p.bounds.tau == pytest.approx((-5.9, 5.9)) and p.bounds.tau_rate == pytest.approx(9.5)
    # tau1(0) = 0 sits on the lower bound of [0, 6]: that side cannot move
    q = dataclasses.replace(straight_power, bounds=dataclasses.replace(straight_power.bounds, tau=(0.0, 6.0)))
    assert backed_off(q, {"tau": 0.1}).bounds.tau == pytest.approx((0.0, 5.9))
    with pytest.raises(ValueError, match="leaves too little"):
        backed_off(straight_power, {"tau_rate": 6.0})


def test_margins_add_up_and_are_kept_when_a_constraint_holds_again(straight_power):
    p, m = widened(straight_power, {}, {"tau_rate": 0.01})
    assert m == {"tau_rate": 0.02} and p.bounds.tau_rate == pytest.approx(9.98)
    p, m = widened(straight_power, m, {"tau": 0.001})
    assert m == pytest.approx({"tau_rate": 0.02, "tau": 0.002})
    assert p.bounds.tau_rate == pytest.approx(9.98) and p.bounds.tau == pytest.approx((-5.998, 5.998))


def test_replay_breaks_names_a_crossed_slew_bound(straight_power):
    t = np.linspace(0.0, 7.0, 701)
    rep = {k: np.zeros_like(t) for k in straight_power.model.report_names}
    rep["tau1"] = np.clip(10.5 * (t - 1.0), 0.0, 3.0)  # 10.5 N m/s against a 10 N m/s limit
    breaks = replay_breaks(straight_power, Motion(straight_power, rep, t), 1e-6)
    assert set(breaks) == {"tau_rate"} and breaks["tau_rate"] == pytest.approx(0.5, rel=1e-6)
    rep["tau1"] = np.clip(9.5 * (t - 1.0), 0.0, 3.0)
    assert replay_breaks(straight_power, Motion(straight_power, rep, t), 1e-6) == {}


def test_auto_hessian_is_exact_for_a_peak_objective_on_a_small_rollout(straight_power):
    o = shooting.Options()
    assert hessian_of(straight_power, o) == "exact"
    table4 = load_problem(PROBLEMS / "circle_4p5_power.yaml")[0]  # full model, 30 s: too large to expand
    assert hessian_of(table4, o) == "limited-memory"
    effort = dataclasses.replace(straight_power, objective=Objective(effort=1.0))
    assert hessian_of(effort, o) == "limited-memory"
    assert hessian_of(straight_power, o.model_copy(update={"hessian": "limited-memory"})) == "limited-memory"


@pytest.mark.slow
def test_a_spline_over_its_slew_bound_on_the_replay_backs_off_and_keeps_it(straight_power):
    """straight_power over a 20-knot spline: the NLP holds |dtau/dt| <= 10 N m/s on its RK4 grid,
    the spline's slope peaks between grid points and the replay crosses it (by 0.008 N m/s at
    dt 0.02, by 0.05 at dt 0.05, measured); shooting plans again with a margin and the replay keeps
    the bound."""
    o = shooting.Options(profile="cubic_spline", n_knots=20, n_starts=0, dt=0.05)
    res = shooting.solve(straight_power, o)
    assert res.success, res.message
    assert res.stats["back_off"][0]["status"] == "replay_disagrees"
    margin = res.extra["back_off_margins"]["tau_rate"]
    assert 0 < margin < 0.02 * 10.0
    assert "planned with margins" in res.message and f"tau_rate {margin:.3g}" in res.message
    assert res.extra["replay_breaks"] == {} and res.problem.bounds.tau_rate == 10.0  # judged under its own bound
    t, tau = res.replay.measured.t, res.replay.measured.report["tau1"]
    assert np.max(np.abs(np.diff(tau) / np.diff(t))) <= 10.0 + 1e-6
    assert res.replay_metrics["peak_power"] <= 5.05  # the family's optimum, 4.98 W at dt 0.02

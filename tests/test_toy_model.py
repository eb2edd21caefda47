"""A model with three motors (tests/toy_model.py, nothing else names it) solves by collocation
and by the GA, against the closed-form optimum of its least-effort rest-to-rest move."""

from __future__ import annotations

import numpy as np
import pytest
import toy_model

from sphere_opt import Horizon, Objective, Problem, solve

D, T = 1.0, 4.0  # move 1 m in 4 s, rest to rest


def _problem() -> Problem:
    m = toy_model.toy_three_wheels()
    return Problem(
        name="toy_rest_to_rest",
        model=m,
        x0=m.state_from({}),
        horizon=Horizon(T),
        terminal={"x": D, "v": 0.0},
        objective=Objective(effort=1.0),
    )


def _closed_form_effort(problem: Problem) -> float:
    """The wheels' rates are free at T, so only the torques' sum s = J a / Rs moves the shell
    (acceleration a): the least sum of squares splits s equally, sum_k tau_k^2 = s^2 / 3, and the
    least int a^2 dt of a rest-to-rest move of D in T is 12 D^2 / T^3 (a linear in t)."""
    p = problem.model.params
    J = (p.Ms + p.Mp) * p.Rs**2 + p.Is
    return (J / p.Rs) ** 2 / 3 * 12 * D**2 / T**3


def _check_motion(res, tol_bc: float) -> dict:
    m = res.replay_metrics
    assert res.success, res.message
    assert m["boundary_error"] < tol_bc
    assert {"peak_power1", "peak_power2", "peak_power3"} <= set(m)  # a peak per motor, no more
    assert "peak_power4" not in m
    assert m["energy_work_residual"] < 1e-4  # the kinetic energy changes by the three motors' work
    return m


def test_collocation_reaches_the_closed_form_optimum():
    pr = _problem()
    res = solve(pr, "collocation", {"intervals": 30})
    m = _check_motion(res, 1e-6)
    assert m["objective"] == pytest.approx(_closed_form_effort(pr), rel=5e-3)
    tau = res.best.u
    assert tau.shape[0] == 3
    # the optimum shares the shell's torque equally among the motors
    assert np.max(np.abs(tau - tau.mean(axis=0))) < 1e-3 * np.max(np.abs(tau))


def test_ga_finds_a_feasible_move_near_the_optimum():
    pr = _problem()
    res = solve(
        pr, "ga", {"pop_size": 20, "n_gen": 30, "n_runs": 1, "seed": 1, "repair": "terminal", "sampling": "reference"}
    )
    m = _check_motion(res, 0.01)  # the GA's eq_tol
    assert res.control_params.size > 3  # a spline per motor
    # a GA's search follows the last bits of its arithmetic, which differ between CPUs (CI's
    # reduced-SIMD run reached 6.60, this machine 6.40): near the optimum, not at it
    assert m["objective"] == pytest.approx(_closed_form_effort(pr), rel=0.15)

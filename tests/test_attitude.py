"""The shell's attitude (issue 32): the attitude conversions and the geodesic error, the attitude
condition in a problem file and in Python, the guess, the triangle baseline's geometry and (slow)
collocation against it. The octant's exact holonomy is in test_physics.py."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sphere_opt import load_problem
from sphere_opt.core import attitude
from sphere_opt.core.constraints import AttitudeCondition, problem_constraints
from sphere_opt.core.errors import ConfigError
from sphere_opt.core.metrics import compute_metrics
from sphere_opt.models import full_3d
from sphere_opt.models.geodesic import compose, plan_legs
from sphere_opt.models.rotations import quat_matrix_np

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


def test_attitude_forms_agree_and_the_error_is_sign_free():
    q = attitude.from_axis_angle([1, 1, 1], 2 * np.pi / 3)
    assert np.allclose(attitude.quaternion(quat_matrix_np(q)), q) or np.allclose(
        attitude.quaternion(quat_matrix_np(q)), -q
    )
    for spec in ({"quaternion": q.tolist()}, {"axis_angle": {"axis": [2, 2, 2], "angle_deg": 120.0}}):
        assert attitude.geodesic_angle(q, attitude.quaternion(spec)) < 1e-12
    for k in range(4):  # a matrix near each branch of Shepperd's method
        axis = np.eye(3)[k - 1] if k else np.array([0.3, -0.2, 0.9])
        qq = attitude.from_axis_angle(axis, 3.0 if k else 0.4)
        assert attitude.geodesic_angle(qq, attitude.from_matrix(quat_matrix_np(qq))) < 1e-7
    assert attitude.geodesic_angle(q, -q) == 0.0  # q and -q: the same attitude
    assert attitude.geodesic_angle(q, q) == 0.0  # no NaN at zero error
    r = attitude.from_axis_angle([0, 0, 1], 0.3)
    assert np.isclose(attitude.geodesic_angle(np.array([1.0, 0, 0, 0]), r), 0.3)
    with pytest.raises(ConfigError, match="norm 1"):
        attitude.quaternion([1.0, 1.0, 0.0, 0.0])
    with pytest.raises(ConfigError, match="rotation matrix"):
        attitude.quaternion(np.diag([1.0, 1.0, -1.0]))


def test_error_rows_vanish_for_either_sign_and_have_rank_three():
    import casadi as ca

    qT = attitude.from_axis_angle([0, 0, 1], np.pi / 2)
    x = ca.SX.sym("q", 4)
    rows = attitude.error_rows(qT, x)
    f = ca.Function("f", [x], [rows, ca.jacobian(rows, x)])
    for s in (1.0, -1.0):
        r, J = (np.asarray(v) for v in f(s * qT))
        assert np.allclose(r, 0.0, atol=1e-15)
        assert np.linalg.matrix_rank(J) == 3


def test_the_metrics_and_the_constraint_read_the_final_attitude():
    problem, _ = load_problem(PROBLEMS / "reorient_z90.yaml")
    (c,) = [c for c in problem_constraints(problem) if isinstance(c, AttitudeCondition)]
    m = problem.model
    x = np.tile(m.state_from({})[:, None], (1, 3))
    rep = m.evaluate_report(x, np.zeros((2, 3)))
    metrics = compute_metrics(problem, rep, np.array([0.0, 1.0, 2.0]))
    assert np.isclose(metrics["attitude_error"], np.pi / 2)  # still the start's attitude: a quarter turn off
    assert np.allclose(metrics["final_attitude"], [1.0, 0.0, 0.0, 0.0])
    assert metrics["position_error"] == 0.0
    assert np.isclose(metrics["boundary_error"], np.pi / 2)


def test_bad_attitude_in_a_file_is_one_line_naming_the_key(tmp_path):
    text = (PROBLEMS / "reorient_z90.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("axis_angle: {axis: [0.0, 0.0, 1.0], angle_deg: 90.0}", "quaternion: [1, 1, 0, 0]"))
    with pytest.raises(ConfigError, match="attitude.terminal"):
        load_problem(bad)


@pytest.mark.slow
def test_three_legs_reach_the_reconfiguration_targets():
    """models.geodesic finds a triangle maneuver for both problems (the baseline's geometry)."""
    for name in ("reorient_z90", "reconfigure"):
        problem, _ = load_problem(PROBLEMS / f"{name}.yaml")
        x0 = problem.x0
        dp = np.array([problem.terminal["x"], problem.terminal["y"]]) - x0[:2]
        legs = plan_legs(dp, x0[2:6], problem.terminal_attitude, problem.model.params.Rs, 3, starts=24)
        d, qs = compose(legs, problem.model.params.Rs, x0[2:6])
        assert np.allclose(d, dp, atol=1e-9)
        assert attitude.geodesic_angle(problem.terminal_attitude, qs[-1]) < 1e-9


def test_problem_in_python_takes_every_form_and_writes_x0():
    from sphere_opt.core.problem import Horizon, Problem

    m = full_3d()
    q = attitude.from_axis_angle([1, 0, 0], 0.4)
    for spec in (q, quat_matrix_np(q), {"axis_angle": {"axis": [1, 0, 0], "angle": 0.4}}):
        p = Problem("p", m, m.state_from({}), Horizon(5.0), initial_attitude=spec, terminal_attitude=spec)
        assert attitude.geodesic_angle(q, p.x0[2:6]) < 1e-12
        assert attitude.geodesic_angle(q, p.terminal_attitude) < 1e-12
    from sphere_opt.models import planar_exact

    pl = planar_exact()
    with pytest.raises(ConfigError, match="no shell attitude"):
        Problem("p", pl, pl.state_from({}), Horizon(5.0), terminal_attitude=q)


def test_the_file_gives_the_initial_attitude_once(tmp_path):
    text = (PROBLEMS / "reorient_z90.yaml").read_text()
    both = tmp_path / "both.yaml"
    both.write_text(
        text.replace("initial_state: {x: 0.0, y: 0.0}", "initial_state: {x: 0.0, y: 0.0, psi: 0.3}").replace(
            "attitude:\n", "attitude:\n  initial: {quaternion: [1.0, 0.0, 0.0, 0.0]}\n"
        )
    )
    with pytest.raises(ConfigError, match="attitude.initial"):
        load_problem(both)
    one = tmp_path / "one.yaml"
    one.write_text(text.replace("attitude:\n", "attitude:\n  initial: {axis_angle: {axis: [0, 0, 1], angle: 0.3}}\n"))
    problem, _ = load_problem(one)
    assert attitude.geodesic_angle(attitude.from_axis_angle([0, 0, 1], 0.3), problem.x0[2:6]) < 1e-12


def test_the_guess_rolls_the_geodesic_legs_onto_the_target():
    """Collocation's guess on the way to a terminal attitude ends on it (rolled, no spin)."""
    from sphere_opt.core.guess import along_path

    problem, _ = load_problem(PROBLEMS / "octant.yaml")
    g = along_path(problem)
    X = g.x(np.linspace(0.0, g.T, 1001))
    assert attitude.geodesic_angle(problem.terminal_attitude, X[2:6, -1]) < 1e-6
    assert np.hypot(X[0, -1] - problem.terminal["x"], X[1, -1] - problem.terminal["y"]) < 1e-9
    assert np.max(np.abs(X[7])) < 1.3  # the hanging pendulum within collocation's xi guard


@pytest.mark.slow
def test_collocation_reorients_within_the_tolerances_and_beats_the_triangle():
    """Issue 32's criterion: collocation reaches reorient_z90 on the CVODES replay within 1e-3 rad
    and 1 mm, with no more effort than the triangle baseline's (both replayed)."""
    from sphere_opt import solve

    problem, _ = load_problem(PROBLEMS / "reorient_z90.yaml")
    tri = solve(problem, "triangle")
    col = solve(problem, "collocation")
    assert col.success, col.message
    m = col.replay_metrics
    assert m["attitude_error"] <= 1e-3 and m["position_error"] <= 1e-3
    assert m["effort"] <= tri.replay_metrics["effort"]


@pytest.mark.slow
def test_shooting_on_an_attitude_task_ends_in_a_result():
    """Shooting's least squares on reorient_z90, whose trial steps' rollouts diverge: a result (failed or
    not, its replay checked), not scipy's "array must not contain infs or NaNs" raised through."""
    from sphere_opt import solve

    problem, _ = load_problem(PROBLEMS / "reorient_z90.yaml")
    res = solve(problem, "shooting")
    assert res.status in ("success", "failed", "replay_disagrees"), res.message
    assert np.isfinite(res.replay_metrics["attitude_error"])

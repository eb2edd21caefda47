"""The shell's attitude (issue 32): the octant's exact holonomy on the full model, the attitude
conversions and the geodesic error, the attitude condition in a problem file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sphere_opt import load_problem
from sphere_opt.core import attitude
from sphere_opt.core.constraints import AttitudeCondition, problem_constraints
from sphere_opt.core.errors import ConfigError
from sphere_opt.core.metrics import compute_metrics
from sphere_opt.models import full_3d
from sphere_opt.models.geodesic import Leg, compose, plan_legs
from sphere_opt.models.rotations import quat_matrix_np

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


def roll_legs(model, legs, x0, T_leg=1.0):
    """The model's kinematics (its ode's first 8 rows, xdot = Rs wy, ydot = -Rs wx and the
    quaternion rate) integrated along rest-to-rest straight rolls without spin (a quintic
    distance in each leg), to 1e-12: the final (x, y, quaternion)."""
    Rs = model.params.Rs
    q = np.asarray(x0[:8], dtype=float)
    for leg in legs:
        d = np.array([np.cos(leg.beta), np.sin(leg.beta)])

        def rhs(t, qq, leg=leg, d=d):
            s = t / T_leg
            v = leg.s * (30 * s**2 - 60 * s**3 + 30 * s**4) / T_leg  # speed of the quintic rest-to-rest
            u = np.array([-v * d[1] / Rs, v * d[0] / Rs, 0.0, 0.0, 0.0])  # omega = z x v / Rs, no spin
            return np.asarray(model.ode(np.concatenate([qq, u]), np.zeros(2))).ravel()[:8]

        q = solve_ivp(rhs, (0.0, T_leg), q, method="DOP853", rtol=1e-13, atol=1e-14).y[:, -1]
    return q[:2], q[2:6]


def test_octant_turns_the_shell_by_a_quarter_turn_about_z():
    """Forward, sideways, back by a quarter circumference each: the contact point closes an octant
    (area pi Rs^2 / 2) and the shell turns by pi / 2 about the vertical, to 1e-6 rad; the
    target of problems/octant.yaml is that geometry's."""
    problem, _ = load_problem(PROBLEMS / "octant.yaml")
    m = problem.model
    a = np.pi * m.params.Rs / 2
    legs = [Leg(0.0, a), Leg(np.pi / 2, a), Leg(np.pi, a)]
    pos, q = roll_legs(m, legs, problem.x0)
    assert np.hypot(pos[0] - problem.terminal["x"], pos[1] - problem.terminal["y"]) < 1e-9  # [m]
    assert attitude.geodesic_angle(problem.terminal_attitude, q) < 1e-6  # [rad]
    R = quat_matrix_np(q)
    assert np.allclose(R @ [0, 0, 1], [0, 0, 1], atol=1e-9)  # a turn about the vertical only
    assert np.isclose(np.arctan2(R[1, 0], R[0, 0]), -np.pi / 2, atol=1e-6)
    _, qs = compose(legs, m.params.Rs, problem.x0[2:6])  # the closed form of models.geodesic agrees
    assert attitude.geodesic_angle(qs[-1], q) < 1e-9


def test_a_single_roll_does_not_turn_about_z():
    """The counter-case: one leg forward, the same length, is a pure pitch (the test above fails
    for a model that spins while it rolls)."""
    m = full_3d()
    x0 = m.state_from({})
    _, q = roll_legs(m, [Leg(0.0, np.pi * m.params.Rs / 2)], x0)
    assert attitude.geodesic_angle(attitude.from_axis_angle([0, 1, 0], np.pi / 2), q) < 1e-6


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

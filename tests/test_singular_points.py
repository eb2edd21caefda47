"""No NaN where a norm's gradient is singular: at rest, on a path, at a circle's centre. The
model's report and the NLP's path errors are differentiated there and found finite; a norm held
at zero is written on its components; a mesh too coarse for its replay refines itself."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import toy_model

from sphere_opt import Horizon, Objective, Problem, load_problem, solve
from sphere_opt.core.paths import Circle, Lemniscate, Polyline, Spline, safe_sqrt
from sphere_opt.core.problem import PathSpec
from sphere_opt.models import MODELS, build_model
from sphere_opt.nlp.point_functions import path_error_sx

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


def _finite_jacobian(expr: ca.SX, wrt: ca.SX, at: dict) -> np.ndarray:
    f = ca.Function("f", list(at), [expr, ca.jacobian(expr, wrt)])
    value, jac = f(*[ca.DM(v) for v in at.values()])
    return np.concatenate([np.ravel(np.asarray(value)), np.ravel(np.asarray(ca.densify(jac)))])


@pytest.mark.parametrize("name", [*sorted(MODELS), toy_model.NAME])
def test_every_report_quantity_has_finite_derivatives_at_rest(name):
    with toy_model.registered():
        m = build_model(name)
    x, u = ca.SX.sym("x", m.nx), ca.SX.sym("u", m.nu)
    rep = m.report(x=x, u=u)
    z = ca.vertcat(x, u)
    x0 = m.state_from({})
    for q in m.report_names:
        f = ca.Function("f", [z], [ca.jacobian(rep[q], z)])
        J = np.asarray(ca.densify(f(np.concatenate([x0, np.zeros(m.nu)]))))
        assert np.all(np.isfinite(J)), f"{name}: d{q}/d(x, u) is not finite at rest"


PATHS = {
    "circle": Circle((0.0, 2.0), 2.0),
    "polyline": Polyline(((0.0, 0.0), (1.0, 0.0), (1.0, 1.0))),
    "lemniscate": Lemniscate((0.0, 0.0), 2.0),
    "spline": Spline(((0.0, 0.0), (1.0, 1.0), (2.0, 0.0), (3.0, 1.0))),
}
# the singular points: a circle's centre and a point on it; a polyline's vertices and a point on
# a segment (the guess starts on the path); the reference error where the robot is on its point
POINTS = {
    "circle": [(0.0, 2.0), (0.0, 0.0)],
    "polyline": [(0.0, 0.0), (1.0, 0.0), (0.5, 0.0), (1.0, 0.5)],
    "lemniscate": [(0.0, 0.0)],
    "spline": [(0.0, 0.0), (1.0, 1.0)],
}


@pytest.mark.parametrize("kind", sorted(PATHS))
@pytest.mark.parametrize("error", ["radial", "reference"])
def test_path_errors_have_finite_derivatives_at_their_singular_points(kind, error):
    spec = PathSpec(PATHS[kind], error=error)
    x, y, t, T = (ca.SX.sym(n) for n in ("x", "y", "t", "T"))
    err2, errs = path_error_sx(spec, x, y, t, T)
    for px, py in POINTS[kind]:
        vals = _finite_jacobian(ca.vertcat(err2, errs), ca.vertcat(x, y), {x: px, y: py, t: 0.0, T: 10.0})
        assert np.all(np.isfinite(vals)), (kind, error, (px, py), vals)


def test_safe_sqrt_is_sqrt_with_a_zero_slope_at_zero():
    q = ca.SX.sym("q")
    f = ca.Function("f", [q], [safe_sqrt(q), ca.jacobian(safe_sqrt(q), q)])
    assert [float(v) for v in f(0.0)] == [0.0, 0.0]
    for v in (1e-300, 2.0, 7.3):
        root, slope = (float(a) for a in f(v))
        assert root == float(np.sqrt(v)) and slope == pytest.approx(0.5 / np.sqrt(v))
    assert np.sqrt(2.0) == safe_sqrt(2.0)  # NumPy: sqrt itself


def test_a_norm_held_at_zero_is_written_on_its_components(tmp_path):
    m = build_model("full_3d")
    pr = Problem(
        name="p",
        model=m,
        x0=m.state_from({}),
        horizon=Horizon(10.0),
        terminal={"x": 2.0, "y": 1.0, "v": 0.0},
        objective=Objective(effort=1.0),
    )
    assert pr.terminal == {"x": 2.0, "y": 1.0, "vx": 0.0, "vy": 0.0}
    # a non-zero speed is regular: kept; the planar models' v is a signed speed: kept
    assert Problem(name="q", model=m, x0=m.state_from({}), horizon=Horizon(1.0), terminal={"v": 1.0}).terminal == {
        "v": 1.0
    }
    planar = build_model("planar_exact")
    assert Problem(
        name="r", model=planar, x0=planar.state_from({}), horizon=Horizon(1.0), terminal={"v": 0.0}
    ).terminal == {"v": 0.0}
    f = tmp_path / "p.yaml"
    f.write_text(
        "name: p\nkind: optimize\nmodel: {name: full_3d}\nhorizon: {T: 10}\n"
        "terminal: {x: 2.0, y: 1.0, v: 0.0}\nobjective: {effort: 1.0}\n"
    )
    proc = subprocess.run([sys.executable, "-m", "sphere_opt", "validate", str(f)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "terminal v: 0 is solved as vx: 0, vy: 0" in proc.stderr


def test_the_full_model_guess_rolls_towards_a_terminal_point():
    m = build_model("full_3d")
    x_of, _ = m.reference_motion(m.state_from({}), 10.0, {"x": 2.0, "y": 1.0, "vx": 0.0, "vy": 0.0}, None)
    t = np.linspace(0.0, 10.0, 11)
    rep = m.evaluate_report(x_of(t), np.zeros((2, t.size)))
    assert rep["x"][-1] == pytest.approx(2.0, abs=1e-9) and rep["y"][-1] == pytest.approx(1.0, abs=1e-9)
    assert abs(rep["v"][0]) < 1e-5 and abs(rep["v"][-1]) < 1e-5  # rest to rest (rates by finite differences)
    assert np.max(np.abs(rep["v"])) > 0.1  # it moves


def test_a_mesh_too_coarse_for_its_replay_refines_itself():
    """On 50 intervals with |tau| <= 3 N m the replay of straight_power's plan misses x by more
    than the replay tolerance; one refinement (N = 100), warm-started, agrees."""
    problem, _ = load_problem(PROBLEMS / "straight_power.yaml", ["collocation.intervals=50", "bounds.tau=[-3,3]"])
    coarse = solve(problem, options={"refine": 0})
    assert coarse.status == "replay_disagrees"
    res = solve(problem)
    assert res.success, res.message
    assert res.settings["intervals"] == 100
    (r,) = res.stats["refinements"]
    assert r["intervals"] == 50 and r["status"] == "replay_disagrees" and r["iterations"] == coarse.stats.iterations
    assert res.stats["iterations_total"] == res.stats.iterations + r["iterations"]
    assert "after 1 mesh refinement from N = 50" in res.message

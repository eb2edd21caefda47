"""A user's own problem on the first try: the mesh from the horizon and the model's fastest mode,
a free horizon's guess from the distance, a stalled IPOPT stopped with its reason, squared path
distances without a root, and (slow) one generated new task of each kind solved with the defaults."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from sphere_opt import load_problem
from sphere_opt.core.params import RobotParams
from sphere_opt.core.paths import Polyline, Spline
from sphere_opt.core.problem import PathSpec
from sphere_opt.models import build_model
from sphere_opt.nlp.iterations import StallWatch
from sphere_opt.nlp.point_functions import path_error_sx
from sphere_opt.solvers.collocation_options import Options

ROOT = Path(__file__).resolve().parents[1]


def test_fastest_mode_is_the_pendulum_swing_from_the_parameters():
    """0.94 Hz on Table 1's robot on every model; a shorter pendulum swings faster (not a constant)."""
    for name in ("full_3d", "planar_exact", "planar_small_angle"):
        assert build_model(name).fastest_mode_hz == pytest.approx(0.942, abs=0.005)
    p = RobotParams()
    shorter = build_model("planar_exact", p.with_overrides(l=0.5 * p.l)).fastest_mode_hz
    assert shorter > 1.1 * build_model("planar_exact", p).fastest_mode_hz


def test_intervals_from_the_horizon_unless_given():
    problem, _ = load_problem(ROOT / "problems" / "circle_3p5.yaml")  # 30 s on the full model
    f = problem.model.fastest_mode_hz
    assert Options(intervals_per_period=4.0).resolved(problem).intervals == math.ceil(4 * 30 * f) == 114
    assert Options(intervals_per_period=0.5).resolved(problem).intervals == 60  # the floor
    assert Options(intervals=40).resolved(problem).intervals == 40  # a file's own N is kept


def test_a_radial_error_to_a_sampled_curve_is_regularised_by_default():
    s_curve, _ = load_problem(Path(__file__).parent / "first_try" / "s_curve.yaml")  # a spline, radial
    circle, _ = load_problem(ROOT / "problems" / "circle_3p5.yaml")  # a circle, radial: smooth
    assert Options().resolved(s_curve).regularization == 0.01
    assert Options().resolved(circle).regularization == 0.0
    assert Options(regularization=0.0).resolved(s_curve).regularization == 0.0  # a file's own is kept


def test_a_free_horizon_without_a_guess_starts_from_the_distance(tmp_path):
    """The S-curve (9.3 m) starts near sqrt(5.77 d / a) with a = 6 Rs / J = 0.6 m/s^2, not at
    the bounds' midpoint; T_min defaults to a tenth of T_max."""
    problem, _ = load_problem(Path(__file__).parent / "first_try" / "s_curve.yaml")
    h = problem.horizon
    assert h.T_min == pytest.approx(1.6) and h.T_max == 16.0
    P = np.asarray(problem.path.path.polyline.points)
    d = float(np.sum(np.hypot(*np.diff(P, axis=0).T)))
    assert 9.0 < d < 9.5 and h.T == pytest.approx(math.sqrt(10 * math.sqrt(3) / 3 * d / 0.6), rel=1e-3)
    f = tmp_path / "p.yaml"
    f.write_text(
        "kind: optimize\nmodel: {name: planar_exact}\nhorizon: {free: true, T_min: 1, T_max: 20}\n"
        "terminal: {x: 3.0, v: 0.0}\nobjective: {final_time: 1.0}\n"
    )
    p2, _ = load_problem(f)
    assert p2.horizon.T == pytest.approx(math.sqrt(10 * math.sqrt(3) / 3 * 3.0 / 0.6))


def _feed(watch: StallWatch, values) -> bool:
    for v in values:
        if watch({"g": np.array([v])}):
            return True
    return False


def test_stall_watch_stops_a_flat_infeasibility_only():
    flat = [1.0] + [0.5] * 30
    assert _feed(StallWatch([0.0], [0.0], 20, 10.0, 1e-6), flat)
    falling = [10.0 ** (-k / 5) for k in range(60)]  # a factor 10 every 5 iterations
    assert not _feed(StallWatch([0.0], [0.0], 20, 10.0, 1e-6), falling)
    jump = [0.2, 0.9] + [175.0 * 10 ** (-k / 15) for k in range(60)]  # a rest-to-rest task's start
    assert not _feed(StallWatch([0.0], [0.0], 20, 10.0, 1e-6), jump)  # the clock starts at the peak
    tiny = [1e-7] * 60  # below the floor: converging on optimality, not stalled
    assert not _feed(StallWatch([0.0], [0.0], 20, 10.0, 1e-6), tiny)
    w = StallWatch([0.0], [0.0], 20, 10.0, 1e-6)
    _feed(w, flat)
    assert w.stalled and "did not fall by a factor 10 in 20 iterations" in w.describe()


@pytest.mark.parametrize(
    "path", [Polyline(((0.0, 0.0), (2.0, 0.0), (2.0, 2.0))), Spline(((0, 0), (2, 1), (4, 0), (6, -1)))]
)
def test_radial_error_squared_has_an_exact_hessian_on_the_path(path):
    """On the path (q -> 0) the Hessian of the NLP's e^2 is 2 n n^T (trace 2), n the normal;
    written as safe_sqrt(q)^2 it was 0 exactly on the path (the root's slope set to 0 there)."""
    x, y, t, T = (ca.SX.sym(n) for n in ("x", "y", "t", "T"))
    err2, _ = path_error_sx(PathSpec(path, error="radial"), x, y, t, T)
    hess = ca.Function("h", [x, y], [ca.hessian(err2, ca.vertcat(x, y))[0]])
    on = path.polyline.reference(0.3, 1.0) if isinstance(path, Spline) else (1.0, 0.0)
    px, py = (float(np.ravel(c)[0]) for c in on)
    for off in (1e-5, 1e-9, 0.0):  # 0: on the path, where a guess along it puts every point
        H = np.asarray(hess(px, py + off))
        assert np.all(np.isfinite(H)) and np.trace(H) == pytest.approx(2.0, abs=1e-6), (off, H)
    d = float(ca.Function("d", [x, y], [path.distance(x, y)])(px, py + 1e-3))
    assert d == math.sqrt(float(ca.Function("q", [x, y], [err2])(px, py + 1e-3)))  # the same distance


@pytest.mark.slow
def test_one_new_task_of_each_kind_succeeds_on_the_first_try(tmp_path):
    """benchmarks/new_tasks.py's first task of each kind (seed 0), solved by the CLI with the
    defaults only: success, the replay agreeing, within 120 s."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import new_tasks

    rows = [new_tasks.run(name, data, tmp_path, 120.0) for name, data in new_tasks.tasks(0, 1)]
    failed = {r["task"]: r.get("message") or r["error"] for r in rows if not r.get("success")}
    assert len(rows) == len(new_tasks.KINDS) and not failed, failed


@pytest.mark.slow
def test_the_issues_s_curve_succeeds_as_written():
    """#26's task 2: an S-curve through five waypoints within 16 s, free horizon, radial error, no
    solver section: success on the first try, the replay agreeing, the end on time."""
    from sphere_opt import solve

    problem, _ = load_problem(Path(__file__).parent / "first_try" / "s_curve.yaml")
    res = solve(problem)
    assert res.success, res.message
    assert res.replay_metrics["final_time"] <= 16.0 + 1e-9

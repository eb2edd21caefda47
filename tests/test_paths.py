"""Paths: distances on hand-made points, NumPy and CasADi agreeing, reference points moving at
uniform speed, the figure-eight's and the spline's geometry, CSV paths and their config; and
(slow) each new path's problem file solved end to end by collocation."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from sphere_opt.core.paths import Circle, Lemniscate, Polyline, Spline, read_points_csv
from sphere_opt.io.config import ConfigError, load_problem, solver_options
from sphere_opt.solvers import solve

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"

PATHS = {
    "circle": Circle((1.0, -2.0), 3.0, -1, 0.3, 1.0),
    "polyline": Polyline(((0.0, 0.0), (2.0, 0.0), (2.0, 3.0), (5.0, 4.0))),
    "figure8": Lemniscate((0.5, 0.2), 2.0, 1, 0.4),
    "figure8_twice": Lemniscate((0.0, 0.0), 1.5, -1, 0.0, laps=2.0),
    "spline": Spline(((0.0, 0.0), (2.0, 1.0), (4.0, 0.0), (6.0, -1.0), (8.0, 0.0))),
}


def _casadi(fn, *args):
    """Evaluate fn on SX symbols, then numerically: the CasADi branch of a path method."""
    syms = [ca.SX.sym(f"a{k}") for k in range(len(args))]
    out = fn(*syms)
    f = ca.Function("f", syms, [ca.vertcat(*out) if isinstance(out, tuple) else out])
    return np.hstack([np.asarray(f(*[a[i] for a in args])).ravel()[:, None] for i in range(len(args[0]))])


@pytest.mark.parametrize("name", list(PATHS))
def test_numpy_and_casadi_agree(name):
    """distance, reference and tangent: the NumPy and the CasADi branches agree to 1e-9."""
    path = PATHS[name]
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-4, 6, 40), rng.uniform(-4, 5, 40)
    d_ca = _casadi(path.distance, x, y)[0]
    assert np.allclose(path.distance(x, y), d_ca, atol=1e-9, rtol=0)
    T = 17.0
    t = np.concatenate([np.linspace(-1.0, 18.0, 39), [T]])
    for method in (path.reference, path.tangent):
        np_out = np.vstack(method(t, T))
        ca_out = _casadi(lambda s, method=method: method(s, T), t)
        assert np.allclose(np_out, ca_out, atol=1e-9, rtol=0), method.__name__


def test_polyline_distance_on_hand_made_points():
    p = Polyline(((0.0, 0.0), (2.0, 0.0), (2.0, 3.0)))
    x = np.array([1.0, 3.0, -1.0, 2.5, 1.0, 2.0])
    y = np.array([1.0, 0.0, -1.0, 1.5, 2.0, 4.0])
    assert np.allclose(p.distance(x, y), [1.0, 1.0, np.sqrt(2), 0.5, 1.0, 1.0], atol=1e-12)
    assert p.distance(np.array([[1.0, 2.0]]), np.array([[0.0, 1.0]])).shape == (1, 2)  # batch shape kept


def test_circle_distance_and_tangent():
    c = Circle((1.0, 2.0), 3.0, 1, 0.0)
    assert np.allclose(c.distance(np.array([4.3, 1.0, 1.0]), np.array([2.0, 2.0, -1.0])), [0.3, 3.0, 0.0], atol=1e-12)
    tx, ty = c.tangent(np.array([0.0]), 10.0)
    assert np.allclose([tx[0], ty[0]], [0.0, 1.0], atol=1e-12)  # counter-clockwise from angle 0: +y


def test_figure8_geometry():
    """Bernoulli's lemniscate: through its crossing, tips at +-a on its axis, a / sqrt(2) across,
    length 2 * 2.62205755 a (the lemniscate constant); distances to hand-made points."""
    a = 2.0
    f = Lemniscate((0.0, 0.0), a)
    P = np.asarray(f.polyline.points)
    assert np.allclose([P[:, 0].min(), P[:, 0].max()], [-a, a], atol=1e-3)
    assert np.allclose([P[:, 1].min(), P[:, 1].max()], [-a / (2 * np.sqrt(2)), a / (2 * np.sqrt(2))], atol=1e-3)
    assert f.polyline.scale == pytest.approx(2 * 2.62205755429 * a, rel=2e-4)
    x, y = np.array([0.0, a, a + 0.5, -a - 0.25, 0.0]), np.array([0.0, 0.0, 0.0, 0.0, 1.0])
    assert np.allclose(f.distance(x, y)[:4], [0.0, 0.0, 0.5, 0.25], atol=1e-3)
    assert 0.6 < f.distance(x, y)[4] < 1.0  # above the crossing, beyond both lobes' tops
    # the first lobe counter-clockwise: it heads down-right first, is at the tip at T / 4
    xr, yr = f.reference(np.array([0.0, 0.5, 6.0]), 24.0)
    assert abs(xr[0]) < 1e-12 and abs(yr[0]) < 1e-12 and xr[1] > 0 and yr[1] < 0 and xr[2] == pytest.approx(a, abs=1e-4)
    # the mirrored one heads up-right; a rotation turns the whole figure
    assert Lemniscate((0.0, 0.0), a, -1).reference(np.array([0.5]), 24.0)[1][0] > 0
    xr, yr = Lemniscate((1.0, 1.0), a, 1, np.pi / 2).reference(np.array([6.0]), 24.0)
    assert np.allclose([xr[0], yr[0]], [1.0, 1.0 + a], atol=1e-4)


@pytest.mark.parametrize("name", ["polyline", "figure8", "figure8_twice", "spline"])
def test_reference_moves_at_uniform_speed(name):
    """Equal time steps cover equal lengths of the path (laps times its length in all)."""
    path = PATHS[name]
    poly = getattr(path, "polyline", path)
    t = np.linspace(0.0, 10.0, 2001)
    xr, yr = path.reference(t, 10.0)
    step = np.hypot(np.diff(xr), np.diff(yr))
    laps = getattr(poly, "laps", 1.0)
    assert np.sum(step) == pytest.approx(laps * poly.scale, rel=1e-3)
    off = np.abs(step - np.median(step)) > 1e-3 * np.median(step)
    assert np.mean(off) < 0.01 and np.min(step) > 0.8 * np.median(step)  # shorter only across corners
    assert np.allclose([xr[0], yr[0]], poly.points[0]) and np.allclose([xr[-1], yr[-1]], poly.points[-1])


def test_spline_passes_through_its_waypoints_smoothly():
    s = PATHS["spline"]
    W = np.asarray(s.waypoints)
    assert np.max(s.distance(W[:, 0], W[:, 1])) < 1e-3
    tx, ty = s.tangent(np.linspace(0, 1, 400), 1.0)
    turn = np.abs(np.diff(np.unwrap(np.arctan2(ty, tx))))
    assert np.max(turn) < 0.05  # no corner: the heading turns by < 3 deg per 1/400 of the path
    with pytest.raises(ValueError, match="at least 4"):
        Spline(((0.0, 0.0), (1.0, 1.0), (2.0, 0.0)))


def test_laps_need_a_closed_path():
    with pytest.raises(ValueError, match="closed"):
        Polyline(((0.0, 0.0), (1.0, 0.0)), laps=2.0)


def test_csv_points(tmp_path):
    good = tmp_path / "p.csv"
    good.write_text("t,x,y\n0,0,0\n1,1,0.5\n2,2,0\n")
    assert read_points_csv(good) == ((0.0, 0.0), (1.0, 0.5), (2.0, 0.0))
    for text, fragment in (("a,b\n1,2\n", "columns x and y"), ("x,y\n1,zz\n2,3\n", "numbers"), ("x,y\n1,2\n", "two")):
        bad = tmp_path / "bad.csv"
        bad.write_text(text)
        with pytest.raises(ValueError, match=fragment):
            read_points_csv(bad)


BASE = """kind: optimize
model: {name: full_3d}
horizon: {T: 10.0}
objective: {path_error: 1.0}
"""


def test_config_builds_each_new_path(tmp_path):
    (tmp_path / "pts.csv").write_text("x,y\n0,0\n1,0\n2,1\n3,3\n")
    cases = {
        "figure8": ("{type: figure8, a: 1.5, rotation: 0.5, laps: 2}", Lemniscate),
        "spline": ("{type: spline, points: [[0, 0], [1, 1], [2, 0], [3, 1]]}", Spline),
        "csv": ("{type: csv, csv: pts.csv}", Polyline),
        "csv_smooth": ("{type: csv, csv: pts.csv, smooth: true}", Spline),
    }
    for name, (spec, cls) in cases.items():
        f = tmp_path / f"{name}.yaml"
        f.write_text(BASE + f"initial_state: {{x: 0.5, y: -0.5}}\npath: {spec}\n")
        path = load_problem(f)[0].path.path
        assert isinstance(path, cls), name
    assert load_problem(tmp_path / "figure8.yaml")[0].path.path.center == (0.5, -0.5)  # default: the start


@pytest.mark.parametrize(
    "spec, fragment",
    [
        ("{type: figure8}", "needs a"),
        ("{type: spline, points: [[0, 0], [1, 1], [2, 0]]}", "at least four"),
        ("{type: csv}", "needs csv"),
        ("{type: csv, csv: missing.csv}", "no such file"),
        ("{type: spline, points: [[0, 0], [1, 1], [2, 0], [3, 1]], laps: 2}", "laps"),
    ],
)
def test_bad_path_configs(tmp_path, spec, fragment):
    f = tmp_path / "bad.yaml"
    f.write_text(BASE + f"path: {spec}\n")
    with pytest.raises(ConfigError, match=fragment):
        load_problem(f)


# --- end to end: each new path's problem file, solved by collocation from its interpolated guess

# (problem, bound on the replayed RMS error to the reference point [m], on its largest error [m]):
# measured 0.0315 / 0.178 (figure8), 0.0345 / 0.192 (waypoints), 0.0426 / 0.210 (csv_path); the
# largest error is the start's lag behind a reference that sets off at full speed, so the bounds
# leave 20-50 % of room, the RMS bounds less than a tenth of the paths' smallest turn radius
E2E = [("figure8", 0.045, 0.25), ("waypoints", 0.045, 0.25), ("csv_path", 0.055, 0.27)]


@pytest.mark.slow
@pytest.mark.parametrize("name, rms_max, max_max", E2E)
def test_new_path_problems_solve(name, rms_max, max_max):
    problem, cfg = load_problem(PROBLEMS / f"{name}.yaml")
    _, opts = solver_options(cfg, "collocation")
    res = solve(problem, "collocation", opts)
    assert res.success, res.message
    rm = res.replay_metrics
    assert rm["rms_path_error"] < rms_max and rm["max_path_error"] < max_max
    assert rm["constraint_violation"] < 1e-6


def test_batched_reference_with_a_horizon_per_row():
    """The GA scores a population at once: times (B, n) with a horizon per row (B, 1)."""
    f = PATHS["figure8"]
    t = np.vstack([np.linspace(0, 10, 50), np.linspace(0, 20, 50)])
    T = t[:, -1:]
    xr, yr = f.reference(t, T)
    assert xr.shape == (2, 50)
    assert np.allclose(xr[0], xr[1]) and np.allclose(yr[0], yr[1])  # the same fractions of the horizon
    assert f.distance(xr, yr).shape == (2, 50) and np.max(f.distance(xr, yr)) < 1e-9

"""Closed-loop tracking (``sphere_opt.studies.tracking``, ``sphere-opt track``): the error
coordinates, TVLQR and NMPC against the open loop under a mismatched plant, pushes in both
plants, the command's folder, its bad input, and that the library and the CLI agree."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from sphere_opt.cli import main
from sphere_opt.io.config import load_problem
from sphere_opt.io.result import save_result
from sphere_opt.solvers import solve
from sphere_opt.studies.tracking.errors import local, retract, retract_np
from sphere_opt.studies.tracking.folder import track
from sphere_opt.studies.tracking.plan import read_plan
from sphere_opt.studies.tracking.run import Push, closed_loop, run_metrics
from tests.conftest import PROBLEMS


@pytest.fixture(scope="module")
def plan_dir(tmp_path_factory):
    """The paper's Fig. 4 run (2 N m on each motor, a curving path), 4 s of it: a plan well
    inside the torque bounds."""
    problem, _ = load_problem(PROBLEMS / "paper_fig4_forward.yaml")
    problem = dataclasses.replace(problem, horizon=dataclasses.replace(problem.horizon, T=4.0))
    res = solve(problem, "simulate", {"rtol": 1e-10, "atol": 1e-12})
    return save_result(res, tmp_path_factory.mktemp("plan") / "fig4", figures=False)


def test_error_coordinates_invert_the_retraction(plan_dir):
    import casadi as ca

    x = read_plan(plan_dir).X[:, 150]
    e = np.random.default_rng(1).normal(0.0, 1e-3, 12)
    assert np.allclose(local(x, retract_np(x, e)), e, atol=1e-9)
    xs, es = ca.SX.sym("x", 13), ca.SX.sym("e", 12)
    J = ca.Function("J", [xs, es], [ca.jacobian(local(xs, retract(xs, es)), es)])(x, np.zeros(12))
    assert np.allclose(np.asarray(J), np.eye(12), atol=1e-12)


def test_nominal_open_loop_follows_the_plan(plan_dir):
    """No mismatch: the plant under the plan's own torques stays on the plan (the feedforward and
    the reference are the plan's)."""
    plan = read_plan(plan_dir)
    m = run_metrics(plan, closed_loop(plan, "open_loop", "cvodes"))
    assert m["max_tracking_error"] < 1e-5


def test_tvlqr_holds_the_plan_under_a_heavier_pendulum(plan_dir):
    plan = read_plan(plan_dir)
    ol = run_metrics(plan, closed_loop(plan, "open_loop", "cvodes", {"Mp": 1.2}))
    lq = run_metrics(plan, closed_loop(plan, "tvlqr", "cvodes", {"Mp": 1.2}))
    assert ol["max_tracking_error"] > 0.02  # the mismatch matters open loop
    assert lq["max_tracking_error"] < ol["max_tracking_error"] / 5
    assert lq["time_saturated"] == 0.0 and lq["peak_tau1"] <= 6.0


def test_noise_is_seeded(plan_dir):
    plan = read_plan(plan_dir)
    a, b, c = (closed_loop(plan, "tvlqr", "cvodes", noise=1e-3, seed=s) for s in (3, 3, 4))
    assert np.array_equal(a.X, b.X) and not np.array_equal(a.X, c.X)


def test_a_push_moves_the_open_loop_and_tvlqr_recovers(plan_dir):
    plan = read_plan(plan_dir)
    push = Push(1.0, 0.0, 40.0)
    ol = run_metrics(plan, closed_loop(plan, "open_loop", "cvodes", push=push))
    lq = run_metrics(plan, closed_loop(plan, "tvlqr", "cvodes", push=push))
    assert ol["terminal_position_error"] > 0.01
    assert lq["terminal_position_error"] < ol["terminal_position_error"] / 5


def test_a_push_moves_both_plants_alike(plan_dir):
    """The push's generalised force in the Kane model against MuJoCo's applied force."""
    pytest.importorskip("mujoco")
    plan = read_plan(plan_dir)
    push = Push(1.0, 30.0, -20.0)
    cv = closed_loop(plan, "open_loop", "cvodes", push=push)
    mj = closed_loop(plan, "open_loop", "mujoco", push=push)
    moved = np.hypot(*(cv.X[:2, -1] - closed_loop(plan, "open_loop", "cvodes").X[:2, -1]))
    assert moved > 0.05
    assert np.hypot(*(cv.X[:2, -1] - mj.X[:2, -1])) < 0.05 * moved


def test_command_writes_the_folder_and_agrees_with_the_library(plan_dir, tmp_path):
    out = tmp_path / "tr"
    argv = ["track", str(plan_dir), "--controller", "tvlqr", "--mismatch", "Mp=1.2", "--noise", "1e-4"]
    assert main([*argv, "--seed", "2", "--out", str(out)]) == 0
    s = json.loads((out / "track.json").read_text())
    assert {"track_path.png", "track_error.png", "track_torque.png"} <= {p.name for p in out.iterdir()}
    lib = track(plan_dir, "tvlqr", "cvodes", {"Mp": 1.2}, 1e-4, None, 2, write=False).summary
    for k in ("max_path_error", "rms_path_error", "terminal_position_error", "peak_tau1", "time_saturated"):
        assert s[k] == pytest.approx(lib[k], rel=1e-9, abs=1e-12)
    assert s["open_loop_error_ratio"] > 5
    assert main([*argv, "--out", str(out), "--no-figures"]) == 0  # a track folder is replaced whole
    assert not (out / "track_path.png").exists()


@pytest.mark.parametrize(
    "extra",
    [
        ["--mismatch", "Foo=1.1"],
        ["--mismatch", "Mp=0"],
        ["--mismatch", "l=2"],
        ["--mismatch", "mu=0.5"],
        ["--push", "99,1,1"],
        ["--push", "1,2"],
        ["--noise", "-1"],
        ["--controller", "pid"],
    ],
)
def test_bad_input_is_one_line_and_exit_2(plan_dir, tmp_path, capsys, extra):
    code = None
    try:
        code = main(["track", str(plan_dir), "--out", str(tmp_path / "t"), *extra])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    assert code == 2
    assert "Traceback" not in capsys.readouterr().err
    assert not (tmp_path / "t").exists()


def test_not_a_result_folder(tmp_path, capsys):
    assert main(["track", str(tmp_path)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_an_interrupt_leaves_no_folder(plan_dir, tmp_path, monkeypatch):
    from sphere_opt.studies.tracking import figures

    def stop(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(figures, "track_figures", stop)
    assert main(["track", str(plan_dir), "--controller", "open_loop", "--out", str(tmp_path / "t")]) == 130
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_nmpc_holds_the_plan_under_a_heavier_pendulum(plan_dir):
    plan = read_plan(plan_dir)
    opts = {"rti": True}
    ol = run_metrics(plan, closed_loop(plan, "open_loop", "cvodes", {"Mp": 1.2}, dt=0.05))
    mp = run_metrics(plan, closed_loop(plan, "nmpc", "cvodes", {"Mp": 1.2}, nmpc_options=opts))
    assert mp["max_tracking_error"] < ol["max_tracking_error"] / 5


def test_the_feedforward_is_the_plans_torque_law(tmp_path):
    """The plan's CasADi torque law against the cross-check's (collocation's samples, a planar
    plan mapped onto the full model: tau1 = -M)."""
    from sphere_opt.studies.crosscheck.folder import read_result_folder

    problem, _ = load_problem(PROBLEMS / "straight_power.yaml", ["collocation.intervals=20"])
    folder = save_result(solve(problem), tmp_path / "sp", figures=False)
    plan, res = read_plan(folder), read_result_folder(folder)
    t = np.linspace(-0.5, plan.T + 0.5, 377)
    ref = np.array([res.torque()(s) for s in t]).T
    assert np.allclose(plan.tau_at(t), ref, atol=1e-12)
    assert np.ptp(ref[0]) > 0.1 and np.all(ref[1] == 0.0)

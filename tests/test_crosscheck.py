"""The MuJoCo cross-check (``sphere_opt.studies.crosscheck``): agreement with the Kane models, contact
forces, slip, and that a wrong model is caught."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("mujoco")

from sphere_opt.cli import main  # noqa: E402
from sphere_opt.core.params import RobotParams  # noqa: E402
from sphere_opt.io.config import build_problem, load_problem  # noqa: E402
from sphere_opt.io.result import save_result
from sphere_opt.io.schema import ProblemCfg  # noqa: E402
from sphere_opt.solvers import solve  # noqa: E402
from sphere_opt.studies.crosscheck.check import crosscheck  # noqa: E402
from sphere_opt.studies.crosscheck.folder import read_result_folder  # noqa: E402
from sphere_opt.studies.crosscheck.mjmodel import MujocoSettings, build_model  # noqa: E402
from tests.conftest import PROBLEMS  # noqa: E402

MM = 1e-3


def _simulate(tmp_path, name: str, model: str, torques: dict, T: float):
    cfg = ProblemCfg.model_validate(
        {
            "kind": "simulate",
            "name": name,
            "model": {"name": model},
            "torques": torques,
            "final_time": T,
            "integrator": {"method": "cvodes", "rtol": 1e-10, "atol": 1e-12},
        }
    )
    problem = build_problem(cfg)
    res = solve(problem, "simulate", {"rtol": 1e-10, "atol": 1e-12})
    return save_result(res, tmp_path / name, figures=False)


def _fig4(tmp_path, T: float = 20.0):
    problem, _ = load_problem(PROBLEMS / "paper_fig4_forward.yaml")
    if T != problem.horizon.T:
        import dataclasses

        problem = dataclasses.replace(problem, horizon=dataclasses.replace(problem.horizon, T=T))
    res = solve(problem, "simulate", {"rtol": 1e-10, "atol": 1e-12})
    return save_result(res, tmp_path / f"fig4_{T:g}", figures=False)


def test_model_is_built_from_the_parameters():
    import mujoco

    p = RobotParams(Ms=7.0, Mp=3.0, Is=0.5, Rs=0.4, l=0.3)
    m, info = build_model(p)
    body = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)  # noqa: E731
    assert m.body_mass[body("shell")] == 7.0 and m.body_mass[body("pendulum")] == 3.0
    assert np.allclose(m.body_inertia[body("shell")], 0.5)
    assert np.allclose(m.body_ipos[body("pendulum")], [0, 0, -0.3]) and np.allclose(m.body_ipos[body("shell")], 0)
    assert m.body_mass[body("link")] < 1e-6 and np.all(m.body_inertia[body("pendulum")] < 1e-8)
    assert np.allclose(m.jnt_axis[1:], [[0, 1, 0], [1, 0, 0]])  # lam about y, then xi about x
    assert 0 < info["penetration"] < 1e-5 and info["radius"] == pytest.approx(0.4 + info["penetration"] / 2)


def test_fig4_short_agrees_and_contact_forces_match(tmp_path):
    """5 s of Fig. 4 (fast tier): path, joint angles and contact forces against MuJoCo."""
    s, _, _ = crosscheck(_fig4(tmp_path, 5.0), tolerance=MM)
    assert s["ok"] and s["path_diff_max"] < 1e-5
    assert s["lam_diff_max"] < 1e-4 and s["xi_diff_max"] < 1e-4
    W0 = 16 * 9.81
    assert s["normal_force_diff_max"] < 1e-4 * W0 and s["tangential_force_diff_max"] < 1e-4 * W0
    assert s["slip_max"] < 1e-5
    assert s["energy_work_residual_mujoco"] < 1e-3


@pytest.mark.slow
def test_fig4_agrees_over_20_s(tmp_path):
    """Fig. 4 (2 N m on both motors, 20 s): better than 1 mm over the run, and the normal and
    tangential forces within 0.01 N of the model's contact Function."""
    s, _, _ = crosscheck(_fig4(tmp_path), tolerance=MM)
    assert s["ok"], s
    assert s["normal_force_diff_max"] < 0.01 and s["tangential_force_diff_max"] < 0.01
    assert s["friction_required_mujoco"] == pytest.approx(s["friction_required_result"], rel=1e-3)


@pytest.mark.slow
def test_sinusoidal_torques_agree_over_20_s(tmp_path):
    torques = {
        "tau1": {"type": "sine", "amplitude": 3.0, "omega": 1.3, "offset": 0.5},
        "tau2": {"type": "sine", "amplitude": 2.0, "omega": 0.7, "phase": 1.0},
    }
    s, _, _ = crosscheck(_simulate(tmp_path, "sine", "full_3d", torques, 20.0), tolerance=MM)
    assert s["ok"], s
    assert s["lam_diff_max"] < 1e-3 and s["xi_diff_max"] < 1e-3


def test_planar_exact_straight_roll_agrees(tmp_path):
    torques = {"tau1": {"type": "sine", "amplitude": 2.0, "omega": 1.0, "offset": 1.0}}
    s, _, run = crosscheck(_simulate(tmp_path, "planar", "planar_exact", torques, 10.0), tolerance=MM)
    assert s["ok"], s
    assert s["lam_diff_max"] < 1e-4
    assert np.max(np.abs(run.x[1])) < 1e-9 and s["xi_diff_max"] < 1e-9  # MuJoCo's roll stays straight


def test_planar_small_angle_agrees_at_small_angles(tmp_path):
    """Eqs (37)-(38) against exact physics: a gentle torque keeps alpha small and the
    linearisation within a millimetre over 10 s."""
    torques = {"tau1": {"type": "sine", "amplitude": 0.3, "omega": 1.0}}
    s, res, _ = crosscheck(_simulate(tmp_path, "small", "planar_small_angle", torques, 10.0), tolerance=MM)
    assert np.max(np.abs(res.columns["alpha"])) < 0.2
    assert s["ok"], s


@pytest.mark.parametrize("wrong", [{"Mp": 6.3}, {"Ms": 10.5}])
def test_a_wrong_mass_is_caught(tmp_path, wrong):
    """The same torques on a model with one mass 5 % off: the cross-check must fail."""
    folder = _fig4(tmp_path, 5.0)
    meta = json.loads((folder / "result.json").read_text())
    meta["params_robot"].update(wrong)  # MuJoCo now builds the wrong robot
    (folder / "result.json").write_text(json.dumps(meta))
    s, _, _ = crosscheck(folder, tolerance=MM)
    assert s["ok"] is False and s["path_diff_max"] > 10 * MM


def test_too_little_friction_slips_as_predicted(tmp_path):
    """An aggressive plan: straight_power on the exact model needs mu ~ 0.069 (the project's
    prediction); on ground with mu = 0.05 MuJoCo's shell visibly slips, with mu = 0.08 it rolls."""
    pr, _ = load_problem(PROBLEMS / "straight_power_exact.yaml")
    res = solve(pr, "collocation")
    mu_req = res.replay_metrics["friction_required"]
    assert mu_req > 0.05
    folder = save_result(res, tmp_path / "sp", figures=False)
    slip, _, _ = crosscheck(folder, MujocoSettings(mu=0.05), tolerance=MM)
    assert slip["slip_max"] > 0.05 and slip["path_diff_max"] > 0.05 and slip["ok"] is False
    grip, _, _ = crosscheck(folder, MujocoSettings(mu=mu_req * 1.15), tolerance=MM)
    assert grip["slip_max"] < 1e-6 and grip["ok"]


def test_folder_maps_a_planar_start_onto_the_full_model(tmp_path):
    torques = {"tau1": {"type": "constant", "value": 1.0}}
    cfg = {"initial_state": {"x": 0.3, "v": 0.5, "alpha": 0.1}}
    pc = ProblemCfg.model_validate(
        {
            "kind": "simulate",
            "name": "p",
            "model": {"name": "planar_exact"},
            "torques": torques,
            "final_time": 1.0,
            **cfg,
        }
    )
    folder = save_result(solve(build_problem(pc), "simulate"), tmp_path / "p", figures=False)
    r = read_result_folder(folder)
    x = r.full_state0()
    Rs = r.params.Rs
    assert x[0] == pytest.approx(0.3) and x[9] * Rs == pytest.approx(0.5)  # xdot = Rs wy
    assert x[6] == pytest.approx(-(0.1 + 0.3 / Rs), rel=1e-8)  # lam = -(alpha - phi), phi = -x / Rs
    assert np.allclose(r.torque()(0.5), [-1.0, 0.0])  # tau1 = -M


def test_cli_crosscheck(tmp_path, capsys):
    folder = _fig4(tmp_path, 2.0)
    assert main(["crosscheck", str(folder), "--tolerance", "0.001"]) == 0
    s = json.loads((folder / "crosscheck.json").read_text())
    assert s["ok"] is True and (folder / "crosscheck_path.png").exists()
    assert "path_diff_max" in capsys.readouterr().out
    assert main(["crosscheck", str(tmp_path / "nothing")]) == 2  # not a result folder: bad input, as plot's
    err = capsys.readouterr().err
    assert err.startswith("error:") and len(err.strip().splitlines()) == 1
    assert main(["crosscheck", str(folder), "--tolerance", "1e-12", "--no-figures"]) == 1


def test_compare_appends_the_crosscheck(tmp_path):
    from sphere_opt.studies.compare import run_compare

    comp = run_compare(PROBLEMS / "straight_power_exact.yaml", tmp_path, solvers=("collocation",), crosscheck=True)
    s = comp["crosscheck"]["collocation"]
    assert s["path_diff_max"] < MM and s["ok"] is None
    md = (tmp_path / "comparison.md").read_text()
    assert "## MuJoCo cross-check" in md and "collocation/crosscheck_path.png" in md
    assert (tmp_path / "collocation" / "crosscheck_velocity.png").exists()
    assert "crosscheck" in json.loads((tmp_path / "comparison.json").read_text())


def test_solve_with_crosscheck(tmp_path, capsys):
    text = (PROBLEMS / "paper_fig4_forward.yaml").read_text().replace("final_time: 20.0", "final_time: 2.0")
    problem = tmp_path / "fig4_short.yaml"
    problem.write_text(text)
    assert main(["solve", str(problem), "--out", str(tmp_path / "r"), "--crosscheck"]) == 0
    assert "MuJoCo cross-check" in capsys.readouterr().out
    s = json.loads((tmp_path / "r" / "crosscheck.json").read_text())
    assert s["path_diff_max"] < 1e-6 and (tmp_path / "r" / "crosscheck_contact.png").exists()


@pytest.mark.slow
def test_mujoco_reaches_the_reconfiguration_target(tmp_path):
    """Issue 32's criterion in MuJoCo: collocation's reorient_z90 plan, replayed there from its torque
    law, ends within 1e-3 rad of the target attitude and 1 mm of the target position."""
    problem, _ = load_problem(PROBLEMS / "reorient_z90.yaml")
    res = solve(problem, "collocation")
    assert res.success, res.message
    s, _, _ = crosscheck(save_result(res, tmp_path / "rz", figures=False), tolerance=MM)
    assert s["attitude_error_mujoco"] <= 1e-3 and s["position_error_mujoco"] <= MM

"""Peaks and maxima measured on the motion, not on its output grid (issue 27, point 3).

A CVODES motion keeps a dense copy (``Trajectory.dense``: every 1 ms, the torque law's
breakpoints and the output grid, from the one integration) on which its metrics are taken.
Checked: a smooth peak and a kink that fall between coarse output samples are measured; the
breakpoints of each torque profile; the dense copy survives a save and a reload; and the issue's
acceptance, every peak in result.json within 0.1 % of a 1 ms re-sampling of the replay, re-run
with CVODES from the control law saved in the folder.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sphere_opt.core.metrics import compute_metrics
from sphere_opt.core.torques import ControlLaw, CubicSpline, Samples, Sine, ThreePieceSpline
from sphere_opt.dynamics.simulate import measuring_grid, simulate_cvodes
from sphere_opt.io.config import build_problem, load_problem, solver_options
from sphere_opt.io.result import load_result, save_result
from sphere_opt.io.schema import ProblemCfg
from sphere_opt.solvers import solve

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


def _simulated(torque: dict, T: float = 4.0, output_dt: float = 0.25, **bounds):
    """A planar_exact simulation of ``torque`` (a problem file's ``tau1``) on a coarse output grid."""
    cfg = ProblemCfg.model_validate(
        {
            "kind": "simulate",
            "model": {"name": "planar_exact"},
            "torques": {"tau1": torque},
            "final_time": T,
            "output_dt": output_dt,
            "integrator": {"rtol": 1e-10, "atol": 1e-12},
            "bounds": bounds,
        }
    )
    problem = build_problem(cfg)
    return problem, solve(problem, "simulate")


def test_a_smooth_peak_between_output_samples_is_measured():
    """A sine torque: the largest |P| and |tau| lie between the 0.25 s samples. The result's
    peak equals the peak on a 0.1 ms grid (within the 1 ms grid's h^2 error), while the output
    grid alone misses it by more than 0.5 %."""
    # the torque's crests and troughs every 1.25 s from 0.625 s: each midway between two samples
    problem, res = _simulated({"type": "sine", "amplitude": 2.0, "omega": 2 * np.pi / 2.5}, tau=[-1.9, 1.9])
    assert res.success, res.message
    fine = simulate_cvodes(
        problem.model,
        problem.law,
        problem.law_params,
        4.0,
        problem.x0,
        dt_out=1e-4,
        rtol=1e-10,
        atol=1e-12,
        measure_dt=None,
    )
    exact = compute_metrics(problem, fine.report, fine.t)
    grid = compute_metrics(problem, res.trajectory.report, res.trajectory.t)
    m = res.metrics
    assert res.trajectory.t.size == 17 and res.trajectory.dense is not None  # the output grid as asked
    assert m["peak_power1"] == pytest.approx(float(exact["peak_power1"]), rel=1e-5)
    assert float(grid["peak_power1"]) < (1 - 5e-3) * float(exact["peak_power1"])
    # the torque bound is left by 0.1 N m at the sine's crest, which no output sample hits
    assert m["constraint_violation"] == pytest.approx(0.1, abs=1e-5) and m["worst_constraint"] == "tau"
    assert float(grid["constraint_violation"]) < 0.01


@pytest.mark.parametrize("hold", ["linear", "previous"])
def test_a_kink_between_output_samples_is_measured_at_the_breakpoint(hold):
    """A torque spike at t = 0.33 s (between the 0.25 s samples): the torque bound's violation is
    measured exactly, at the law's breakpoint, and so is the power there (both sides of a
    zero-order hold's jump)."""
    spike = {"type": "samples", "times": [0.0, 0.33, 0.7, 2.0], "values": [0.0, 7.0, 0.0, 0.0], "hold": hold}
    problem, res = _simulated(spike, T=2.0, tau=[-6.0, 6.0])
    m = res.metrics
    assert m["constraint_violation"] == pytest.approx(1.0, abs=1e-12) and m["worst_constraint"] == "tau"
    grid = compute_metrics(problem, res.trajectory.report, res.trajectory.t)
    if hold == "linear":
        assert float(grid["constraint_violation"]) == 0.0  # 5.3 and 3.8 N m at 0.25 and 0.5 s
    d = res.trajectory.dense
    assert d is not None and {0.33, 0.7} <= set(d.t.tolist())
    # the largest |P|: at least a 0.1 ms re-sampling's (up to the 1 ms grid's h^2 error on a smooth
    # peak), and above it by no more than the re-sampling misses next to a jump
    fine = simulate_cvodes(
        problem.model,
        problem.law,
        problem.law_params,
        2.0,
        problem.x0,
        dt_out=1e-4,
        rtol=1e-10,
        atol=1e-12,
        measure_dt=None,
    )
    exact = float(np.abs(fine.report["power1"]).max())
    assert exact * (1 - 1e-5) <= m["peak_power1"] <= exact * (1 + 1e-3)


def test_the_torque_profiles_know_their_breakpoints():
    assert Sine().breakpoints([1, 2, 0, 0], 3.0).size == 0
    assert np.allclose(CubicSpline(5).breakpoints(np.zeros(5), 2.0), [0.0, 0.5, 1.0, 1.5, 2.0])
    assert np.allclose(ThreePieceSpline().breakpoints([0, 2.0, 1, 0.5, 2, 3], 4.0), [0.5, 2.0])
    assert np.allclose(Samples([0.0, 1.0, 3.0]).breakpoints([0, 1, 2], 3.0), [0.0, 1.0, 3.0])
    prev = Samples([0.0, 1.0, 3.0], hold="previous").breakpoints([0, 1, 2], 3.0)
    eps = 1e-9
    assert np.allclose(prev, [0.0, 1.0 - eps, 1.0, 3.0 - eps, 3.0], rtol=0, atol=1e-15)
    law = ControlLaw((Samples([0.5, 5.0]), Sine()))
    assert np.allclose(law.breakpoints([0, 0, 1, 1, 0, 0], 4.0), [0.5])  # within [0, T] only


def test_the_measuring_grid_holds_the_output_grid_and_the_breakpoints():
    t = measuring_grid(1.0, 0.25, np.array([0.1234, 0.5 + 1e-14, 2.0]))
    assert np.all(np.diff(t) > 0) and np.diff(t).max() <= 1e-3 + 1e-12
    assert set(np.linspace(0, 1, 5).tolist()) <= set(t.tolist()) and 0.1234 in t
    assert not np.any(np.abs(t - 0.5 - 1e-14) < 1e-15)  # a breakpoint on an output time is that time
    assert t[-1] == 1.0 and measuring_grid(1.0, 0.25, np.zeros(0), step=0.5).size == 5  # never coarser than the output


def test_the_dense_copy_is_saved_and_reloaded(tmp_path):
    problem, res = _simulated({"type": "sine", "amplitude": 2.0, "omega": 2.3, "phase": 0.4})
    out = save_result(res, tmp_path / "r", figures=False)
    assert (out / "trajectory_dense.npz").exists()
    back = load_result(out)  # raises unless every metric, measured again, equals the saved one
    assert back.trajectory.dense is not None and back.trajectory.dense.t.size == res.trajectory.dense.t.size
    assert back.metrics["peak_power1"] == res.metrics["peak_power1"]


PEAKS = (
    "peak_",
    "max_path_error",
    "friction_required",
    "normal_force_max",
    "tangential_force_max",
    "constraint_violation",
    "boundary_error",
    "energy_work_residual",
)


def _resampled(d: dict, problem):
    """A 1 ms re-sampling of the folder's trusted motion with CVODES, from the control law in
    result.json (collocation's torque samples, or the simulated problem's law), at the
    integrator's settings recorded there."""
    s = d["settings"]
    p = np.asarray(d["control_params"], dtype=float)
    if d["solver"] == "collocation":
        desc = d["extra"]["control_law"]
        law = ControlLaw(tuple(Samples(desc["times"], desc["hold"]) for _ in range(problem.model.nu)))
        rtol, atol, method = s["replay_rtol"], s["replay_atol"], s["replay_integrator"]["scheme"]
    else:
        law, rtol, atol, method = problem.law, s["rtol"], s["atol"], "bdf"
    T = float(d["replay"]["metrics"]["final_time"] if "replay" in d else d["metrics"]["final_time"])
    tr = simulate_cvodes(
        problem.model,
        law,
        p,
        T,
        problem.x0,
        dt_out=1e-3,
        rtol=rtol,
        atol=atol,
        max_num_steps=200000,
        method=method,
        measure_dt=None,
    )
    m = compute_metrics(problem, tr.report, tr.t)
    m["energy_work_residual"] = tr.energy_work_residual()
    return m


@pytest.mark.parametrize("name, solver", [("straight_power", "collocation"), ("paper_fig4_forward", "simulate")])
def test_every_peak_in_result_json_is_within_0p1_pct_of_a_1ms_resampling(tmp_path, name, solver):
    problem, cfg = load_problem(PROBLEMS / f"{name}.yaml")
    _, opts = solver_options(cfg, solver)
    res = solve(problem, solver, opts)
    assert res.success, res.message
    out = save_result(res, tmp_path / name, figures=False)
    d = json.loads((out / "result.json").read_text())
    saved = d["replay"]["metrics"] if "replay" in d else d["metrics"]
    ref = _resampled(d, problem)
    peaks = [k for k in saved if k.startswith(PEAKS) and saved[k] is not None]
    assert {"peak_power1", "peak_power_sum", "friction_required", "constraint_violation"} <= set(peaks)
    bad = {
        k: (saved[k], float(ref[k]))
        for k in peaks
        if not abs(saved[k] - float(ref[k])) <= 1e-3 * abs(float(ref[k])) + 1e-9
    }
    assert not bad, f"{name} {solver}: result.json against a 1 ms re-sampling: {bad}"

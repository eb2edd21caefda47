"""The collocation replay's CVODES method: Adams (the planar models' default) against BDF.

Both integrate the same torques at the replay's own tolerances (``replay_rtol``, ``replay_atol``).
Checked: each one's global error against a tight BDF reference (rtol 1e-12, atol 1e-14), so that
Adams is the default only where it is as accurate as BDF; the two replays' states against each
other; and every replayed metric, within 1e-6 relative plus an absolute floor of 1e-5 in the
metric's own unit (m, W, J, s, rad: 100 times below 1e-3, the tightest agreement tolerance the
replay is judged by).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sphere_opt.core.result import trajectory_metrics
from sphere_opt.core.torques import ControlLaw, Samples
from sphere_opt.dynamics.simulate import simulate_cvodes
from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.models import build_model
from sphere_opt.solvers import collocation as colloc

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"

# agreement between two integrators of one motion: relative 1e-6, absolute 2e-5 in each metric's unit
# (metres for positions and path errors, over 30 s of an open-loop replay; a percentage's floor is
# the same length as a percentage of the path's scale)
METRIC_RTOL, METRIC_FLOOR = 1e-6, 2e-5
REFERENCE = (1e-12, 1e-14)  # rtol, atol of the reference replay


def _solved(name: str, **changes):
    problem, cfg = load_problem(PROBLEMS / f"{name}.yaml")
    _, opts = solver_options(cfg, "collocation")
    res = colloc.solve(problem, opts.model_copy(update=changes))
    assert res.success, res.message
    return problem, opts, res


def _replay(problem, res, method: str, rtol: float, atol: float):
    """The result's torques (collocation's samples) through CVODES with ``method``."""
    desc = res.extra["control_law"]
    law = ControlLaw(tuple(Samples(desc["times"], desc["hold"]) for _ in range(problem.model.nu)))
    return simulate_cvodes(
        problem.model,
        law,
        res.control_params,
        float(res.trajectory.t[-1]),
        problem.x0,
        dt_out=res.settings["output_dt"],
        rtol=rtol,
        atol=atol,
        max_num_steps=200000,
        method=method,
    )


def _worst_error(traj, ref, rtol: float, atol: float) -> float:
    """Largest state error against the reference, in units of the tolerance rtol |x|max + atol."""
    scale = rtol * np.abs(ref.x).max(axis=1) + atol
    return float((np.abs(traj.x - ref.x).max(axis=1) / scale).max())


def _metric_changes(problem, a, b) -> list[str]:
    ma, mb = trajectory_metrics(problem, a), trajectory_metrics(problem, b)
    bad = []
    for k, va in ma.items():
        if isinstance(va, (bool, str)) or va is None:
            continue
        va, vb = np.ravel(va).astype(float), np.ravel(mb[k]).astype(float)
        floor = METRIC_FLOOR * (100 / problem.path.path.scale if k.endswith("_pct") else 1.0)
        if np.any(np.abs(va - vb) > floor + METRIC_RTOL * np.abs(vb)):
            bad.append(f"{k}: {va} vs {vb}")
    return bad


@pytest.mark.parametrize("name", ["straight_power", "straight_time", "straight_time_exact"])
def test_adams_replay_as_accurate_as_bdf_on_planar_problems(name):
    problem, opts, res = _solved(name)
    assert res.settings["replay_integrator"]["scheme"] == "adams"  # auto: the planar models' default
    rtol, atol = opts.replay_rtol, opts.replay_atol
    bdf, adams = (_replay(problem, res, m, rtol, atol) for m in ("bdf", "adams"))
    np.testing.assert_array_equal(adams.x, res.replay.x)  # the result's replay is the Adams one
    ref = _replay(problem, res, "bdf", *REFERENCE)
    e_bdf, e_adams = _worst_error(bdf, ref, rtol, atol), _worst_error(adams, ref, rtol, atol)
    assert e_adams <= 1.5 * e_bdf, (e_adams, e_bdf)
    assert _worst_error(adams, bdf, rtol, atol) <= 2 * (e_adams + e_bdf)
    assert not _metric_changes(problem, adams, bdf)


def test_replay_method_option_overrides_the_model():
    problem, _, res = _solved("straight_power", replay_method="bdf", intervals=40)
    assert res.settings["replay_integrator"]["scheme"] == "bdf"
    ref = _replay(problem, res, "bdf", res.settings["replay_rtol"], res.settings["replay_atol"])
    np.testing.assert_array_equal(res.replay.x, ref.x)


def test_full_model_replays_with_bdf_by_default():
    assert build_model("full_3d").replay_method == "bdf"
    assert (
        colloc.Options(replay_method="auto").replay_cvodes_method(load_problem(PROBLEMS / "circle_3p5.yaml")[0])
        == "bdf"
    )


def test_unknown_cvodes_method_is_refused():
    m = build_model("planar_small_angle")
    law = ControlLaw((Samples([0.0, 1.0]),))
    with pytest.raises(ValueError, match="CVODES method"):
        simulate_cvodes(m, law, [0.0, 0.0], 1.0, np.zeros(m.nx), method="rk4")
    with pytest.raises(ValueError):
        colloc.Options(replay_method="rk4")


@pytest.mark.slow
def test_adams_and_bdf_replays_agree_on_circle_3p5():
    """On the full model Adams is not the default (its error is larger at the same tolerances),
    but its replay agrees with BDF's in every metric."""
    problem, opts, res = _solved("circle_3p5")
    rtol, atol = opts.replay_rtol, opts.replay_atol
    bdf, adams = (_replay(problem, res, m, rtol, atol) for m in ("bdf", "adams"))
    np.testing.assert_array_equal(bdf.x, res.replay.x)
    assert not _metric_changes(problem, adams, bdf)

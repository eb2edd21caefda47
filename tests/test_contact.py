"""Contact forces: the models' ``contact`` Function, its metrics and the friction bound."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from sphere_opt.core.metrics import compute_metrics, constraint_violations, contact_metrics, friction_violation
from sphere_opt.core.params import RobotParams
from sphere_opt.core.torques import ControlLaw, Sine
from sphere_opt.dynamics.simulate import simulate_cvodes
from sphere_opt.io.config import build_problem
from sphere_opt.io.result import save_result
from sphere_opt.io.schema import ProblemCfg
from sphere_opt.models import full_3d, planar_exact, planar_small_angle

P = RobotParams()
W0 = (P.Ms + P.Mp) * P.g


@pytest.mark.parametrize("factory", [full_3d, planar_exact, planar_small_angle])
def test_at_rest_the_ground_carries_the_weight(factory):
    m = factory()
    x = m.state_from({})
    out = m.contact(x=x, u=np.zeros(m.nu))
    assert float(out["N"]) == pytest.approx(W0, rel=1e-12)
    assert np.allclose(np.asarray(out["F_t"]), 0.0, atol=1e-12)


@pytest.mark.parametrize("factory", [full_3d, planar_exact])
def test_contact_force_is_the_rate_of_momentum(factory):
    """Along a CVODES motion, N k + F_t - W0 k equals the numerical derivative of the total
    momentum (shell + pendulum), computed here from positions alone."""
    m = factory()
    law = ControlLaw((Sine(),) * m.nu)
    p = np.tile([1.5, 2.0, 0.3, 0.5], m.nu)
    x0 = m.state_from({})
    tr = simulate_cvodes(m, law, p, 3.0, x0, dt_out=1e-3, rtol=1e-11, atol=1e-12)
    rep = tr.report
    # centre of mass of shell + pendulum, from the report's positions
    if len(m.ground) == 1:  # the planar kinematics
        xm = rep["x"] + P.l * np.sin(rep["alpha"])
        ym = np.zeros_like(xm)
        zm = P.Rs - P.l * np.cos(rep["alpha"])
    else:
        xm, ym = rep["x"] + rep["pend_dx"], rep["y"] + rep["pend_dy"]
        zm = P.Rs - np.sqrt(P.l**2 - rep["pend_dx"] ** 2 - rep["pend_dy"] ** 2)  # it hangs below the centre here
    com = (P.Ms * np.vstack([rep["x"], rep["y"], np.full_like(xm, P.Rs)]) + P.Mp * np.vstack([xm, ym, zm])) / (
        P.Ms + P.Mp
    )
    dt = tr.t[1] - tr.t[0]
    acc = (com[:, 2:] - 2 * com[:, 1:-1] + com[:, :-2]) / dt**2 * (P.Ms + P.Mp)
    F = np.vstack([rep["contact_Fx"], rep["contact_Fy"], rep["contact_N"] - W0])[:, 1:-1]
    assert np.max(np.abs(F - acc)) < 1e-3 * W0


def test_contact_metrics_on_a_hand_made_motion():
    rep = {
        "contact_N": np.array([100.0, 50.0, 80.0]),
        "contact_Fx": np.array([3.0, 3.0, 0.0]),
        "contact_Fy": np.array([4.0, 4.0, 8.0]),
    }
    m = contact_metrics(rep)
    assert m["friction_required"] == pytest.approx(0.1)  # 5 / 50
    assert m["normal_force_min"] == 50.0 and m["tangential_force_max"] == 8.0
    rep_lift = {**rep, "contact_N": np.array([100.0, -1.0, 80.0])}
    assert np.isinf(contact_metrics(rep_lift)["friction_required"])


def _problem(**bounds):
    cfg = ProblemCfg.model_validate(
        {
            "kind": "optimize",
            "model": {"name": "planar_exact"},
            "horizon": {"T": 7.0},
            "terminal": {"x": 5.0},
            "bounds": bounds,
        }
    )
    return build_problem(cfg)


def test_friction_violation_is_zero_in_the_cone_and_positive_when_lifting():
    pr = _problem(friction=0.1)
    rep = {"contact_N": np.array([100.0, 60.0]), "contact_Fx": np.array([5.0, 6.0]), "contact_Fy": np.zeros(2)}
    assert friction_violation(pr, rep, 0.1) == 0.0
    assert friction_violation(pr, rep, 0.09) == pytest.approx((6.0 - 0.09 * 60) / W0)
    lift = {**rep, "contact_N": np.array([100.0, -1.0]), "contact_Fx": np.zeros(2)}
    for mu in (0.1, 10.0, 1e6):  # no mu makes a negative normal force feasible
        assert friction_violation(pr, lift, mu) > 0


def test_friction_bound_in_config_and_constraints():
    pr = _problem(friction=0.3)
    assert pr.bounds.friction == 0.3
    assert _problem().bounds.friction is None
    with pytest.raises(ValueError):  # pydantic's ValidationError
        _problem(friction=0.0)
    n = 5
    rep = {k: np.zeros(n) for k in pr.model.report_names}
    rep["contact_N"] = np.full(n, W0)
    assert "friction" in constraint_violations(pr, rep, np.linspace(0, 1, n))
    assert "friction" not in constraint_violations(_problem(), rep, np.linspace(0, 1, n))


def test_ga_reads_the_contact_force_when_friction_is_bounded():
    from sphere_opt.search.fitness import needed_report

    assert {"contact_N", "contact_Fx", "contact_Fy"} <= set(needed_report(_problem(friction=0.3)))
    assert "contact_N" not in needed_report(_problem())


def test_every_result_reports_the_friction_it_needs():
    m = planar_exact()
    law = ControlLaw((Sine(),))
    tr = simulate_cvodes(m, law, [2.0, 1.0, 0.0, 0.0], 4.0, np.zeros(4))
    met = compute_metrics(_problem(), tr.report, tr.t)
    F = np.abs(tr.report["contact_Fx"])
    assert float(met["friction_required"]) == pytest.approx(np.max(F / tr.report["contact_N"]))
    assert 0 < float(met["friction_required"]) < 1


def test_collocation_keeps_the_plan_in_the_friction_cone():
    """straight_power on the exact model needs mu ~ 0.069 unconstrained; bounded at 0.055 the
    plan changes, costs more peak power, and its CVODES replay needs no more than the bound."""
    from sphere_opt.io.config import load_problem
    from sphere_opt.solvers import solve
    from tests.conftest import PROBLEMS

    pr, _ = load_problem(PROBLEMS / "straight_power_exact.yaml")
    free = solve(pr, "collocation")
    mu_free = free.replay_metrics["friction_required"]
    assert mu_free > 0.06
    bounded = solve(dataclasses.replace(pr, bounds=dataclasses.replace(pr.bounds, friction=0.055)), "collocation")
    assert bounded.success, bounded.message
    assert bounded.metrics["friction_required"] <= 0.055 * (1 + 1e-5)  # IPOPT's tolerance
    assert bounded.replay_metrics["friction_required"] <= 0.055 * 1.01
    assert bounded.replay_metrics["objective"] > free.replay_metrics["objective"]


def test_every_result_folder_has_the_contact_figure(tmp_path):
    from sphere_opt.core.result import Result

    m = planar_exact()
    tr = simulate_cvodes(m, ControlLaw((Sine(),)), [2.0, 1.0, 0.0, 0.0], 2.0, np.zeros(4))
    res = Result(problem=_problem(friction=0.2), solver="simulate", message="", status="success", trajectory=tr)
    out = save_result(res, tmp_path / "r")
    assert (out / "contact.png").stat().st_size > 0
    meta = json.loads((out / "result.json").read_text())
    assert 0 < meta["metrics"]["friction_required"] < 0.2 and meta["metrics"]["normal_force_min"] > 0

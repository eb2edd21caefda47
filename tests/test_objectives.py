"""Objective terms and constraints as data: the registries, the new ``energy`` term, the
constraint objects behind the violation keys, and the per-batch cache of path errors."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from sphere_opt.core import objectives
from sphere_opt.core.constraints import problem_constraints
from sphere_opt.core.metrics import compute_metrics, constraint_violations
from sphere_opt.core.motion import Motion
from sphere_opt.core.problem import Objective
from sphere_opt.io.config import load_problem
from sphere_opt.io.schema import ObjectiveCfg
from sphere_opt.nlp.structure import structure_of
from sphere_opt.solvers import solve

ROOT = Path(__file__).resolve().parents[1]


def _problem(name="straight_power"):
    return load_problem(ROOT / "problems" / f"{name}.yaml")[0]


def _report(problem, t, **signals):
    rep = {k: np.zeros_like(t) for k in problem.model.report_names}
    rep.update({k: np.asarray(v, dtype=float) for k, v in signals.items()})
    return rep


def test_every_registered_term_has_a_weight_a_metric_and_a_config_field():
    pr = _problem("circle_3p5")
    fields = {f.name for f in dataclasses.fields(Objective)}
    t = np.linspace(0.0, 1.0, 5)
    m = compute_metrics(pr, _report(pr, t), t)
    for term in objectives.TERMS:
        assert term.name in fields and term.name in ObjectiveCfg.model_fields and term.name in m
        assert term.form(pr.objective) in objectives.FORMS
    assert objectives.names() == tuple(t.name for t in objectives.TERMS)
    with pytest.raises(ValueError, match="unknown objective term"):
        objectives.get("nope")


def test_energy_is_the_work_without_recovery_on_a_hand_made_motion():
    pr = _problem("circle_3p5")  # two motors (the planar models have one)
    t = np.array([0.0, 1.0, 2.0, 3.0])
    # motor 1 drives (+2 W) then brakes (-2 W): net work 0 J, energy |P1| integrated = 6 J;
    # motor 2 a triangle 0, 1, 1, 0 W: 2 J
    rep = _report(pr, t, power1=[2.0, 2.0, -2.0, -2.0], power2=[0.0, 1.0, 1.0, 0.0])
    m = compute_metrics(dataclasses.replace(pr, objective=Objective(energy=2.0)), rep, t)
    assert m["energy"] == pytest.approx(8.0, abs=1e-12)
    assert m["objective"] == pytest.approx(16.0, abs=1e-12)
    # batched (B, n) like every metric
    both = {k: np.stack([v, 2 * v]) for k, v in rep.items()}
    assert compute_metrics(pr, both, t)["energy"] == pytest.approx([8.0, 16.0], abs=1e-12)


def test_minimising_energy_by_collocation_beats_the_peak_power_optimum_on_energy():
    pr = _problem()
    peak = solve(pr, "collocation")
    low = solve(dataclasses.replace(pr, objective=Objective(energy=1.0)), "collocation")
    assert peak.success and low.success, (peak.message, low.message)
    e_peak, e_low = peak.replay_metrics["energy"], low.replay_metrics["energy"]
    assert e_low < e_peak - 0.5  # J: measured 20.8 against 24.1
    assert low.replay_metrics["constraint_violation"] <= 1e-3
    # the slack form is exact: the NLP's energy is the quadrature of |P|, and no motor can spend
    # less than the net work it does
    assert low.extra["nlp_terms"]["energy"] == pytest.approx(e_low, rel=0.01)
    assert e_low >= abs(low.replay.work[-1]) - 1e-9


def test_violation_keys_are_the_constraint_names_in_order():
    for name, expected in (
        ("circle_4p5_power", ["bc:tau1@0", "bc:tau2@0", "tau", "tau_rate", "path_tolerance", "sweep"]),
        (
            "straight_time",
            ["bc:tau1@0", "bc:x@T", "bc:v@T", "bc:alpha@T", "bc:alpha_dot@T", "bc:tau1@T", "tau", "tau_rate", "power"],
        ),
    ):
        pr = _problem(name)
        t = np.linspace(0.0, 1.0, 6)
        assert list(constraint_violations(pr, _report(pr, t), t)) == expected
        assert [c.name for c in problem_constraints(pr)] == expected
    kinds = {c.name: c for c in problem_constraints(pr)}
    assert kinds["bc:x@T"].kind == "boundary" and kinds["bc:x@T"].quantity == "x" and kinds["bc:x@T"].at == "T"
    assert kinds["tau"].kind == "bound" and kinds["power"].kind == "path"


def test_constraint_shapes_carry_no_numbers_so_other_numbers_share_the_nlp():
    pr = _problem("straight_time")
    other = dataclasses.replace(
        pr, bounds=dataclasses.replace(pr.bounds, power=5.0), terminal={k: v + 0.5 for k, v in pr.terminal.items()}
    )
    args = ("radau", 3, 20, "explicit", "local", {}, None, 0)
    assert structure_of(pr, *args) == structure_of(other, *args)
    cap = next(c for c in problem_constraints(pr) if c.name == "power")
    assert cap.cap == pytest.approx(6.604) and cap.shape().cap is None


def test_a_motion_computes_the_path_error_once(monkeypatch):
    pr = _problem("circle_3p5")
    calls = {"n": 0}
    distance = type(pr.path.path).distance

    def counting(self, x, y):
        calls["n"] += 1
        return distance(self, x, y)

    monkeypatch.setattr(type(pr.path.path), "distance", counting)
    t = np.linspace(0.0, 1.0, 7)[None, :].repeat(3, axis=0)
    rep = {k: np.random.default_rng(0).normal(size=t.shape) for k in pr.model.report_names}
    motion = Motion(pr, rep, t)
    compute_metrics(pr, rep, t, motion)
    constraint_violations(pr, rep, t, motion)
    assert calls["n"] == 1


def test_shooting_refuses_a_term_it_does_not_carry_in_one_line():
    pr = dataclasses.replace(_problem(), objective=Objective(energy=1.0))
    with pytest.raises(ValueError, match="does not carry the objective term 'energy'"):
        solve(pr, "shooting", {"n_starts": 1, "dt": 0.5, "compiled": False})

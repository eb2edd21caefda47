"""Every registered model provides the physics its callers need (``Model`` API): motors, ground
position, steady conditions, the state from position and speed, the reference motion of an
initial guess, the embedding into the full 3-D model and the plot groups, each consistent with
the model's own Functions."""

from __future__ import annotations

import numpy as np
import pytest
import toy_model

from sphere_opt.core.paths import Circle
from sphere_opt.core.problem import PathSpec
from sphere_opt.models import MODELS, build_model

NAMES = sorted(MODELS) + [toy_model.NAME]  # the registered models, and a three-motor one of the tests'


@pytest.fixture(scope="module", params=NAMES)
def model(request):
    with toy_model.registered():
        yield build_model(request.param)


def test_names_the_model_declares_exist(model):
    rep, states = set(model.report_names), set(model.state_names)
    assert len(model.motors) == model.nu
    for m in model.motors:
        assert {m.torque, m.power, m.rate} <= rep
    assert set(model.ground) <= rep and 1 <= len(model.ground) <= 2
    assert set(model.steady) <= rep and all(v == 0.0 for v in model.steady.values())
    assert set(model.position_scale) <= states and all(s > 0 for s in model.position_scale.values())
    assert model.guard_angle is None or model.guard_angle in rep
    assert set(model.unwrap) <= rep
    assert model.dynamics_form in ("explicit", "implicit")
    assert model.torque_profile in ("cubic_spline", "three_piece")
    for g in model.plot_groups:
        assert set(g.names) <= rep | states and g.caption


def test_state_from_position_and_speed_matches_the_report(model):
    spec = {"x": 0.7, "v": -0.3} if "v" in model.state_keys else {"x": 0.7, "y": -0.2, "omega": (0.1, 0.6, 0.0)}
    x = model.state_from(spec)
    assert x.shape == (model.nx,)
    rep = model.evaluate_report(x[:, None], np.zeros((model.nu, 1)))
    assert rep["x"][0] == pytest.approx(0.7, abs=1e-15)
    if "v" in spec:
        assert rep["v"][0] == pytest.approx(-0.3, abs=1e-15)
    else:
        assert rep["y"][0] == pytest.approx(-0.2, abs=1e-15)
        assert rep["vx"][0] == pytest.approx(model.params.Rs * 0.6, abs=1e-15)
    with pytest.raises(ValueError, match="not a state quantity"):
        model.state_from({"no_such_quantity": 1.0})


def test_position_scale_measures_the_distance_travelled(model):
    """One unit of a position state moves the report's ground position by its scale [m]."""
    x0 = model.state_from({})
    rep0 = model.evaluate_report(x0[:, None], np.zeros((model.nu, 1)))
    for name, scale in model.position_scale.items():
        x = x0.copy()
        x[model.index(name)] += 1.0
        rep = model.evaluate_report(x[:, None], np.zeros((model.nu, 1)))
        moved = np.hypot(*(rep[k][0] - rep0[k][0] for k in ("x", "y")))
        assert moved == pytest.approx(scale, rel=1e-12)


def test_reference_motion_starts_at_x0_and_has_the_right_shapes(model):
    """Starts where x0 is, with x0's attitude (its rates are the motion's own)."""
    x0 = model.state_from({})
    path = PathSpec(Circle((0.0, 2.0), 2.0, 1, -np.pi / 2, 1.0), "radial", None, 0.0, True)
    x_of, u_of = model.reference_motion(x0, 4.0, {"x": 1.0, "v": 0.0}, None if len(model.ground) == 1 else path)
    t = np.linspace(0.0, 4.0, 9)
    X, U = x_of(t), u_of(t)
    assert X.shape == (model.nx, t.size) and U.shape == (model.nu, t.size)
    rep = model.evaluate_report(X, U)
    assert rep["x"][0] == pytest.approx(0.0, abs=1e-12) and rep["y"][0] == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(X[model.quat_slice or slice(0, 0), 0], x0[model.quat_slice or slice(0, 0)], atol=1e-12)
    if len(model.ground) == 1:  # the planar guess meets the terminal position
        assert rep["x"][-1] == pytest.approx(1.0, abs=1e-12)
    else:  # the full guess rolls onto the circle
        assert np.hypot(rep["x"][-1], rep["y"][-1] - 2.0) == pytest.approx(2.0, abs=0.05)


def test_to_full_3d_keeps_position_and_maps_the_motor(model):
    x = model.state_from({"x": 0.4})
    u = np.full((model.nu, 1), 0.5)
    rep = model.evaluate_report(x[:, None], u)
    try:
        full = model.to_full_3d(rep)
    except NotImplementedError:  # an optional part of the API: a model need not embed in the full one
        pytest.skip(f"{model.name} has no embedding into the full 3-D model")
    assert full["x"][0] == pytest.approx(0.4, abs=1e-15)
    assert abs(full["tau1"][0]) == pytest.approx(0.5)
    assert set(full) >= {"x", "y", "theta", "lam", "xi", "wy", "tau1", "tau2"}


def test_steady_arrival_conditions_hold_when_rolling_on_idle():
    """At rest, pendulum down, motors idle, the steady conditions are met (they vanish)."""
    for name in NAMES:
        with toy_model.registered():
            m = build_model(name)
        x = m.state_from({})
        rep = m.evaluate_report(x[:, None], np.zeros((m.nu, 1)))
        assert all(abs(rep[k][0] - v) < 1e-12 for k, v in m.steady.items()), name

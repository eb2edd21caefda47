"""Torque profiles: knots, continuity and the paper's spline conditions."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from sphere_opt.core.torques import Constant, ControlLaw, CubicSpline, Samples, Sine, ThreePieceSpline

P3 = [1.0, 5.0, 3.0, 20.0, 2.0, 4.0]  # M0, t1, M1, t2, M2, Mf
T = 30.0


def _derivs(profile, p, T, t):
    ts = ca.SX.sym("t")
    e = profile.expr(ts, ca.DM(p), T)
    d1 = ca.jacobian(e, ts)
    d2 = ca.jacobian(d1, ts)
    F = ca.Function("F", [ts], [e, d1, d2])
    return [float(v) for v in F(t)]


def test_three_piece_passes_through_knots():
    s = ThreePieceSpline()
    vals = s([0.0, 5.0, 20.0, 30.0], P3, T)
    np.testing.assert_allclose(vals, [1.0, 3.0, 2.0, 4.0], atol=1e-12)


def test_three_piece_zero_slope_at_start_and_c2_at_knots():
    s = ThreePieceSpline()
    assert abs(_derivs(s, P3, T, 0.0)[1]) < 1e-12
    for tk in (5.0, 20.0):
        left = np.array(_derivs(s, P3, T, tk - 1e-7))
        right = np.array(_derivs(s, P3, T, tk + 1e-7))
        np.testing.assert_allclose(left, right, atol=1e-5)


def test_three_piece_degrees():
    """f1 and f3 are quadratics (third derivative zero), f2 a quartic."""
    s = ThreePieceSpline()
    ts = ca.SX.sym("t")
    e = s.expr(ts, ca.DM(P3), T)
    d3 = ca.Function("d3", [ts], [ca.jacobian(ca.jacobian(ca.jacobian(e, ts), ts), ts)])
    assert abs(float(d3(2.0))) < 1e-12 and abs(float(d3(25.0))) < 1e-12
    assert abs(float(d3(12.0))) > 1e-6


def test_cubic_spline_interpolates_and_is_natural():
    c = CubicSpline(6)
    knots = [0.0, 1.0, -2.0, 0.5, 3.0, 0.0]
    tk = np.linspace(0, 7.0, 6)
    np.testing.assert_allclose(c(tk, knots, 7.0), knots, atol=1e-12)
    d = _derivs(c, knots, 7.0, 1e-9)
    assert abs(d[2]) < 1e-6  # natural end: zero curvature
    # C2 across an interior knot
    np.testing.assert_allclose(_derivs(c, knots, 7.0, tk[2] - 1e-7), _derivs(c, knots, 7.0, tk[2] + 1e-7), atol=1e-5)


def test_cubic_spline_reproduces_a_line():
    c = CubicSpline(4)
    t = np.linspace(0, 3, 31)
    np.testing.assert_allclose(c(t, [0, 1, 2, 3], 3.0), t, atol=1e-12)


def test_samples_linear_and_hold(tmp_path):
    lin = Samples([0.0, 1.0, 2.0])
    np.testing.assert_allclose(lin([0.0, 0.5, 1.5, 5.0], [0.0, 2.0, 4.0], 2.0), [0.0, 1.0, 3.0, 4.0])
    zoh = Samples([0.0, 1.0, 2.0], hold="previous")
    np.testing.assert_allclose(zoh([0.0, 0.5, 1.5, 5.0], [0.0, 2.0, 4.0], 2.0), [0.0, 0.0, 2.0, 4.0])
    f = tmp_path / "tau.csv"
    f.write_text("t,tau\n0,1\n1,3\n")
    times, values = Samples.read_csv(f)
    assert times.tolist() == [0.0, 1.0] and values.tolist() == [1.0, 3.0]
    with pytest.raises(ValueError):
        Samples([0.0, 0.0])


def test_sine_constant_and_law():
    law = ControlLaw((Sine(), Constant()))
    out = law.evaluate([0.0, np.pi / 2], [2.0, 1.0, 0.0, 0.5, -1.0], 10.0)
    np.testing.assert_allclose(out, [[0.5, 2.5], [-1.0, -1.0]], atol=1e-12)
    assert law.n_params == 5 and law.param_names[0] == "u0.amplitude"


def test_cubic_spline_has_no_gap_at_knots_on_any_grid():
    """Every time in [0, T] falls in exactly one piece: at a knot that lies on the sample grid the
    value is the spline's, never 0 (piece i ended at i*h + h, piece i+1 began at (i+1)*h, and in
    floating point the two differ)."""
    from sphere_opt.core.torques import CubicSpline

    K, T = 36, 7.0
    sp = CubicSpline(K)
    p = np.ones(K) * 2.0  # a constant spline: 2 everywhere
    t = np.linspace(0.0, T, 351)
    np.testing.assert_allclose(sp(t, p, T), 2.0, rtol=0, atol=1e-12)

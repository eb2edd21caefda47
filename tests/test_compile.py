"""Native compilation: cache, fallback to CasADi's virtual machine, bit-identical results."""

from __future__ import annotations

import numpy as np
import pytest

from sphere_opt.core.torques import ControlLaw, Sine
from sphere_opt.dynamics import compile as so_compile
from sphere_opt.dynamics.simulate import RK4Rollout
from sphere_opt.models import planar_exact


def _law():
    return ControlLaw((Sine(),))


def test_fallback_to_vm_with_a_warning(monkeypatch):
    monkeypatch.setattr(so_compile, "find_compiler", lambda: None)
    with pytest.warns(RuntimeWarning, match="virtual machine"):
        ro = RK4Rollout(planar_exact(), _law(), 50, compiled=True)
    assert ro.native is None
    tr = ro(np.zeros(4), [1.0, 2.0, 0.0, 0.0], 1.0)
    assert np.all(np.isfinite(tr.x))


def test_compiled_is_cached_and_identical_to_casadi_external(tmp_path, monkeypatch):
    monkeypatch.setenv("SPHERE_OPT_CACHE", str(tmp_path))
    ro = RK4Rollout(planar_exact(), _law(), 200, compiled=True)
    assert ro.native is not None and len(list(tmp_path.glob("*.so"))) == 1
    RK4Rollout(planar_exact(), _law(), 200, compiled=True)  # second build: a cache hit
    assert len(list(tmp_path.glob("*.so"))) == 1
    P = np.array([[1.0, 2.0, 0.0, 0.0], [0.5, 3.0, 1.0, 0.2], [2.0, 1.0, 0.3, -0.5]]).T
    X, U = ro.batch(np.zeros(4), P, 2.0)
    for j in range(P.shape[1]):
        Xe, Ue, _ = ro.fn(np.zeros(4), P[:, j], 2.0)  # CasADi's own call of the same library
        assert np.array_equal(X[j], np.asarray(Xe)) and np.array_equal(U[j], np.asarray(Ue))
    vm = RK4Rollout(planar_exact(), _law(), 200, compiled=False)
    Xv, _ = vm.batch(np.zeros(4), P, 2.0)
    np.testing.assert_allclose(X, Xv, rtol=0, atol=1e-12)  # VM and native code agree to rounding


def test_rollout_equals_a_plain_rk4_loop():
    """The compiled rollout (law coefficients hoisted out of the steps, common subexpressions
    merged) is classical RK4 of the model's ODE and law, to rounding."""
    model, law, n, T = planar_exact(), _law(), 100, 2.0
    p = np.array([0.5, 3.0, 1.0, 0.2])
    X, U = RK4Rollout(model, law, n, compiled=True).batch(np.zeros(4), p[:, None], T)

    def f(x, t):
        u = law.evaluate([t], p, T)[:, 0]
        return np.asarray(model.ode(x, u)).ravel()

    h, x, xs = T / n, np.zeros(4), [np.zeros(4)]
    for k in range(n):
        t = k * h
        k1 = f(x, t)
        k2 = f(x + h / 2 * k1, t + h / 2)
        k3 = f(x + h / 2 * k2, t + h / 2)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + f(x + h * k3, t + h))
        xs.append(x)
    np.testing.assert_allclose(X[0], np.array(xs).T, rtol=0, atol=1e-12)
    np.testing.assert_allclose(U[0], law.evaluate(np.linspace(0, T, n + 1), p, T), rtol=0, atol=1e-14)


def test_ldlt_solve_matches_a_general_solve():
    """The full model's M^-1 f by the unrolled LDL^T equals a general solve (to 1e-12, relative
    with a floor of 1) at random states, and solves the implicit form M udot = f."""
    import casadi as ca

    from sphere_opt.models.full_3d import full_3d
    from sphere_opt.models.kane import solve_ldlt

    rng = np.random.default_rng(3)
    A = rng.random((5, 5))
    A = A @ A.T + 0.1 * np.eye(5)
    b = rng.random(5)
    got = np.asarray(ca.Function("s", [], [solve_ldlt(ca.SX(A), ca.SX(b))])()["o0"]).ravel()
    np.testing.assert_allclose(got, np.linalg.solve(A, b), rtol=1e-12, atol=1e-12)
    m = full_3d()
    for _ in range(200):
        x = rng.normal(size=13)
        x[2:6] /= np.linalg.norm(x[2:6])
        x[7] = rng.uniform(-1.3, 1.3)  # away from the singular xi = +-90 deg
        u = rng.uniform(-6, 6, 2)
        xdot = np.asarray(m.ode(x, u)).ravel()
        res = np.asarray(m.implicit(x, u, xdot)).ravel()
        assert np.max(np.abs(res)) < 1e-12 * (1 + np.max(np.abs(xdot)))


@pytest.mark.parametrize("how", ["fails", "is_stopped"])
def test_a_compile_that_fails_or_is_stopped_leaves_no_partial_library(tmp_path, monkeypatch, how):
    """The compiler wrote part of the library, then failed or was stopped by a Ctrl-C: the cache
    holds neither the library nor the partial file (a background compile relies on this)."""
    import subprocess

    import casadi as ca

    monkeypatch.setenv("SPHERE_OPT_CACHE", str(tmp_path))
    x = ca.SX.sym("x")
    F = ca.Function("partial_test", [x], [x + 1])

    def compiler(cmd, **kwargs):
        out = cmd[cmd.index("-o") + 1]
        with open(out, "wb") as fh:
            fh.write(b"half a library")
        if how == "is_stopped":
            raise KeyboardInterrupt
        return subprocess.CompletedProcess(cmd, 1, "", "error: no")

    monkeypatch.setattr(so_compile.subprocess, "run", compiler)
    if how == "is_stopped":
        with pytest.raises(KeyboardInterrupt):
            so_compile.compile_to_library(F, ("-O1",), "partial_test", b"k")
    else:
        with pytest.warns(RuntimeWarning, match="compilation failed"):
            assert so_compile.compile_to_library(F, ("-O1",), "partial_test", b"k") is None
    assert list(tmp_path.iterdir()) == []

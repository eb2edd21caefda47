"""Native compilation: cache, fallback to CasADi's virtual machine, bit-identical results."""
from __future__ import annotations

import numpy as np
import pytest

from sphere_opt import compile as so_compile
from sphere_opt.models import planar_exact
from sphere_opt.simulate import RK4Rollout
from sphere_opt.torques import ControlLaw, Sine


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

"""The paper's polynomial baseline: quintic fit, unstable vs quasi-static inversion, replays."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sphere_opt import solve
from sphere_opt.io.config import load_problem
from sphere_opt.solvers.polynomial import quintic

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


def test_quintic_meets_boundary_conditions():
    c = quintic(7.0, (0.0, 0.0, 0.0), (5.0, 1.5, 0.0))
    P = np.polynomial.polynomial
    for t, want in ((0.0, (0, 0, 0)), (7.0, (5.0, 1.5, 0.0))):
        got = [P.polyval(t, P.polyder(c, k)) for k in range(3)]
        np.testing.assert_allclose(got, want, atol=1e-10)


def test_forward_inversion_diverges_and_quasi_static_does_not():
    problem, _ = load_problem(PROBLEMS / "straight_power.yaml")
    fwd = solve(problem, "polynomial", {"inversion": "forward"})
    assert not fwd.success and fwd.status == "diverged"
    qs = solve(problem, "polynomial", {"inversion": "quasi_static"})
    assert qs.success
    alpha = qs.trajectory.x[1]
    assert np.all(np.isfinite(alpha)) and np.max(np.abs(alpha)) < 0.2


def test_polynomial_peak_power_and_replays():
    problem, cfg = load_problem(PROBLEMS / "straight_power.yaml")
    res = solve(problem, "polynomial")
    planned = res.metrics["peak_power1"]
    paper = cfg.paper["peak_power_polynomial"]
    assert abs(planned - paper) / paper < 0.01, planned  # 6.633 W against the paper's 6.604 W
    rep = res.extra["replays"]
    for name in ("planar_exact", "full_3d"):
        assert abs(rep[name]["final_v"] - 1.5) < 0.03 and abs(rep[name]["final_x"] - 5.0) < 0.03
    # tau2 = 0 keeps the full model planar: both replays agree (the reduction, again)
    assert abs(rep["planar_exact"]["final_x"] - rep["full_3d"]["final_x"]) < 1e-6

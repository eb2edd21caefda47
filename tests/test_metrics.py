"""Metrics on hand-made motions: the join time and the error after joining mean their names."""

import numpy as np
import pytest

from sphere_opt.core.metrics import join_time

T = np.linspace(0.0, 10.0, 101)  # 0.1 s apart


def crossing_leaving_rejoining():
    """Error 1 m falling to 0 at t = 2 s, out again (0.2 m) over 4-5 s, back within from 6 s."""
    err = np.clip(1.0 - 0.5 * T, 0.0, None)
    err[(T > 4.0 - 1e-9) & (T < 5.0 + 1e-9)] = 0.2
    err[(T > 5.0) & (T < 6.0)] = 0.2 - 0.2 * (T[(T > 5.0) & (T < 6.0)] - 5.0)
    err[T >= 6.0 - 1e-9] = 0.01
    return err


def test_join_time_is_the_first_time_after_which_the_error_stays_within():
    err = crossing_leaving_rejoining()
    tj, worst = join_time(err, T, 0.05)
    # first crossing at 1.9 s (error 1 - 0.5 t = 0.05) does not count: it leaves again at 4 s;
    # the error falls back through 0.05 on 5-6 s (0.2 - 0.2 (t - 5) = 0.05 at t = 5.75 s)
    assert float(tj) == pytest.approx(5.75, abs=1e-9)
    assert float(worst) == pytest.approx(0.04, abs=1e-9)  # the 5.8 s sample, the first after joining
    assert np.all(err[T > 5.75] <= 0.05) and np.any(err[(T > 1.9) & (T < 5.75)] > 0.05)


def test_join_time_never_joined_throughout_and_batched():
    err = crossing_leaving_rejoining()
    out_at_end = err.copy()
    out_at_end[-1] = 0.3  # leaves at the very end: never joined
    always = np.full_like(T, 0.01)
    tj, worst = join_time(np.stack([err, out_at_end, always]), T, 0.05)
    assert tj[0] == pytest.approx(5.75) and np.isinf(tj[1]) and np.isinf(worst[1])
    assert tj[2] == 0.0 and worst[2] == pytest.approx(0.01)


def test_timed_lag_floor_from_the_model_and_the_torque_bound():
    """The floor under the timed circle's largest error: below what collocation reaches (12.58 %
    of the radius, README), about v^2 / (2 a) for the acceleration a along the path's start, and
    higher under a tighter torque bound."""
    import dataclasses
    from pathlib import Path

    from sphere_opt.core.metrics import steady_accelerations, timed_lag_floor
    from sphere_opt.io.config import load_problem

    problem, _ = load_problem(Path(__file__).resolve().parents[1] / "problems" / "circle_3p5_timed.yaml")
    f = timed_lag_floor(problem)
    assert 5.0 < f["lag_pct"] < 12.58
    acc = steady_accelerations(problem)
    assert np.allclose(acc, -np.roll(acc, len(acc) // 2, axis=0), atol=1e-9)  # symmetric bounds: a(-tilt) = -a(tilt)
    a_x = acc[:, 0].max()  # the reference sets off along +x
    assert f["lag"] == pytest.approx(f["reference_speed"] ** 2 / (2 * a_x), rel=0.1)
    tight = dataclasses.replace(problem, bounds=dataclasses.replace(problem.bounds, tau=(-3.0, 3.0)))
    assert timed_lag_floor(tight)["lag_pct"] > f["lag_pct"] + 1.0

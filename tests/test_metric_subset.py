"""compute_metrics(names=...): the asked-for metrics only, each bit-identical to the full set's,
and nothing else computed (the GA's search asks for its objectives alone)."""

from pathlib import Path

import numpy as np
import pytest

from sphere_opt.core.metrics import compute_metrics
from sphere_opt.core.motion import Motion
from sphere_opt.io.config import load_problem

ROOT = Path(__file__).resolve().parents[1]


def batch(problem, B: int = 3, n: int = 41, seed: int = 0):
    """A made-up batch of B motions: every report quantity random, on times 0..T (B, n)."""
    rng = np.random.default_rng(seed)
    rep = {k: rng.normal(size=(B, n)) for k in problem.model.report_names}
    t = np.linspace(0.0, 1.0, n)[None, :] * np.array([5.0, 6.0, 7.0])[:B, None]
    return rep, t


@pytest.mark.parametrize("name", ["circle_3p5", "straight_power"])
@pytest.mark.parametrize(
    "names",
    [
        ("objective",),
        ("objective", "peak_power1", "max_path_error_pct"),
        ("worst_constraint", "boundary_error", "no_such_metric"),
    ],
)
def test_a_subset_is_the_full_sets_values(name, names):
    problem, _ = load_problem(ROOT / "problems" / f"{name}.yaml")
    rep, t = batch(problem)
    with np.errstate(all="ignore"):
        full = compute_metrics(problem, rep, t)
        some = compute_metrics(problem, rep, t, names=names)
    assert list(some) == [k for k in full if k in names]  # the full set's order, unknown names skipped
    for k, v in some.items():
        assert np.array_equal(v, full[k]), k


def test_the_objective_alone_leaves_the_rest_uncomputed():
    """circle_3p5 minimises the RMS path error: asking for the objective computes no swept angle,
    no motor peaks and no constraint violations."""
    problem, _ = load_problem(ROOT / "problems" / "circle_3p5.yaml")
    rep, t = batch(problem)
    mo = Motion(problem, rep, t)
    m = compute_metrics(problem, rep, t, mo, names=("objective",))
    assert list(m) == ["objective"]
    assert "rms_path_error" in vars(mo)
    assert not {"swept_angle", "motor_peaks", "violations"} & set(vars(mo))

"""GA initial sampling about the reference fit, and penalty constraint handling (issue #12)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sphere_opt.cli import main
from sphere_opt.core.encoding import fit_genes, reference_torque_genes
from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.search.sampling import initial_population
from sphere_opt.search.scalar import penalised
from sphere_opt.solvers import solve
from sphere_opt.solvers.ga import Options, encoding_for
from sphere_opt.solvers.multistart import reference_guess

ROOT = Path(__file__).resolve().parents[1]
CIRCLE = str(ROOT / "problems" / "circle_3p5.yaml")


def _enc(name="circle_3p5", **update):
    p, cfg = load_problem(ROOT / "problems" / f"{name}.yaml")
    _, opts = solver_options(cfg, "ga")
    opts = opts.model_copy(update=update)
    return p, opts, encoding_for(p, opts)


@pytest.mark.parametrize("name", ["circle_3p5", "straight_power"])
@pytest.mark.parametrize("radius", [0.05, 0.2, 1.0])
def test_reference_population_is_in_the_box_about_the_reference_genes(name, radius):
    p, opts, enc = _enc(name, sampling="reference", sampling_radius=radius)
    X = initial_population(opts, enc, None, 3, None)
    z_ref = fit_genes(enc, reference_guess(p))
    assert X.shape == (opts.pop_size, enc.n_var)
    assert np.array_equal(X[0], z_ref) and np.array_equal(reference_torque_genes(enc), z_ref)
    assert np.all(X >= enc.lower) and np.all(X <= enc.upper)
    half = 0.5 * radius * (enc.upper - enc.lower)
    assert np.all(np.abs(X - z_ref) <= half * (1 + 1e-12) + 1e-12)
    # the draws fill the box rather than sit on the reference (a test that can fail)
    assert np.all(np.max(np.abs(X[1:] - z_ref), axis=0) > 0.5 * np.minimum(half, enc.upper - z_ref))


def test_reference_population_is_seeded():
    _, opts, enc = _enc(sampling="reference", sampling_radius=0.1)
    a, b = initial_population(opts, enc, None, 5, None), initial_population(opts, enc, None, 5, None)
    c = initial_population(opts, enc, None, 6, None)
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_a_guess_comes_before_the_reference():
    _, opts, enc = _enc(sampling="reference", sampling_radius=0.1)
    g = enc.lower + 0.25 * (enc.upper - enc.lower)
    X = initial_population(opts, enc, None, 5, g[None, :])
    assert np.array_equal(X[0], g) and np.array_equal(X[1], reference_torque_genes(enc)) and len(X) == opts.pop_size


def test_penalty_is_objective_plus_weighted_violation():
    F, cv = np.array([1.0, 0.5, 2.0]), np.array([0.0, 10.0, 0.0])
    assert np.allclose(penalised(F, cv, 0.1), [1.0, 1.5, 2.0])
    assert list(np.argsort(penalised(F, cv, 0.01))) == [1, 0, 2]  # a small weight lets violation win


@pytest.mark.parametrize(
    "bad, fragment",
    [
        ("ga.sampling_radius=0", "sampling_radius"),
        ("ga.sampling_radius=1.5", "sampling_radius"),
        ("ga.sampling=near", "sampling"),
        ("ga.penalty_weight=-1", "penalty_weight"),
        ("ga.constraint_handling=soft", "constraint_handling"),
    ],
)
def test_bad_sampling_and_penalty_values_are_one_line_errors(bad, fragment, capsys):
    assert main(["validate", CIRCLE, "--set", bad]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and fragment in err, err


def test_penalty_takes_one_objective():
    with pytest.raises(ValueError, match="penalty takes one objective"):
        Options(constraint_handling="penalty", objectives=["peak_power1", "peak_power2"])


def test_penalised_cmaes_spends_at_most_its_budget_and_reports_the_true_objective():
    p, opts, _ = _enc(
        "straight_power",
        algorithm="cmaes",
        sampling="reference",
        constraint_handling="penalty",
        penalty_weight=1.0,
        pop_size=10,
        n_gen=5,
        n_runs=1,
        sigma=0.05,
    )
    res = solve(p, "ga", opts)
    assert 50 - 10 < res.stats["rollouts"] <= 50
    assert res.history["best"][-1] == pytest.approx(res.metrics["objective"], rel=1e-9)
    # same seed, same result
    again = solve(p, "ga", opts)
    assert np.array_equal(res.control_params, again.control_params)


@pytest.mark.slow
def test_the_files_ga_beats_the_paper_on_circle_3p5_within_its_budget():
    """circle_3p5's GA section (one penalised CMA-ES run from the reference fit) on the paper's
    4,000 rollouts: largest radial error below the paper's 3.14 % (measured, seed 1: 0.479 %;
    benchmarks/results/spline_ceiling.json, row ga_paper and ga_seed_spread)."""
    p, opts, _ = _enc(seed=1)
    assert (opts.algorithm, opts.sampling, opts.constraint_handling) == ("cmaes", "reference", "penalty")
    res = solve(p, "ga", opts)
    assert res.success, res.message
    assert res.stats["rollouts"] <= 4000
    assert res.replay_metrics["max_path_error_pct"] < 1.0 < 3.14


@pytest.mark.slow
def test_a_penalised_run_answers_its_best_feasible_candidate():
    """straight_time, w = 1 s, seed 1: the best by the penalised scalar is infeasible (measured:
    5.607 s, infeasible); a feasible candidate was evaluated, and that is the answer (5.622 s)."""
    p, opts, _ = _enc(
        "straight_time",
        algorithm="cmaes",
        sampling="reference",
        sigma=0.05,
        constraint_handling="penalty",
        penalty_weight=1.0,
        n_runs=1,
        n_gen=200,
        seed=1,
    )
    res = solve(p, "ga", opts)
    assert res.success, res.message
    assert res.history["best_cv"][-1] == 0.0 and res.history["best"][-1] == pytest.approx(res.metrics["objective"])

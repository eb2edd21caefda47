"""The GA solver: encoding, batched fitness, determinism, a known optimum, failing rollouts,
interrupts, minimum time, the two stages and the command line.

Fast by default (planar models, small budgets; the full model only with a handful of
candidates). ``--slow`` adds the paper budget on every problem file that accepts ``solver: ga``.
"""

from __future__ import annotations

import dataclasses
import json
import signal
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from pydantic import ValidationError

from sphere_opt.core.encoding import Encoding, EncodingSettings
from sphere_opt.core.metrics import compute_metrics
from sphere_opt.core.problem import Horizon, Objective
from sphere_opt.core.result import Result
from sphere_opt.dynamics.simulate import RK4Rollout
from sphere_opt.io.config import load_config, load_problem
from sphere_opt.io.result import save_result
from sphere_opt.search.fitness import WORST_F, BatchFitness, FitnessSettings
from sphere_opt.solvers import ga

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
SMALL = dict(pop_size=10, n_gen=6, n_runs=1)


def strict_json(path: Path):
    """json.load that rejects NaN and Infinity (not JSON)."""

    def bad(c):
        raise ValueError(f"non-standard JSON constant {c}")

    return json.loads(path.read_text(), parse_constant=bad)


@pytest.fixture(scope="module")
def straight():
    return load_problem(PROBLEMS / "straight_power.yaml")[0]


@pytest.fixture(scope="module")
def circle():
    return load_problem(PROBLEMS / "circle_3p5.yaml")[0]


# encoding -------------------------------------------------------------------------------------


@pytest.mark.parametrize("knots", ["fractions", "sorted"])
def test_three_piece_knots_always_ordered(circle, knots):
    g = 0.5
    kb = (0.0, 30.0) if knots == "sorted" else None
    enc = Encoding(circle, EncodingSettings("three_piece", knot_encoding=knots, min_knot_gap=g, knot_time_bounds=kb))
    rng = np.random.default_rng(0)
    Z = rng.uniform(enc.lower, enc.upper, (2000, enc.n_var))
    Z[:5] = enc.lower  # the corners too
    Z[5:10] = enc.upper
    P, T = enc.decode(Z)
    for k in (0, 6):
        t1, t2 = P[:, k + 1], P[:, k + 3]
        assert np.all(t1 >= g - 1e-12) and np.all(t2 - t1 >= g - 1e-12) and np.all(t2 <= T - g + 1e-12)
    if knots == "fractions":  # a bijection on the box: encode inverts decode
        np.testing.assert_allclose(enc.encode(P)[10:], Z[10:], atol=1e-12)


def test_torque_conditions_pinned(straight):
    K = 8
    enc = Encoding(straight, EncodingSettings("cubic_spline", n_knots=K))
    assert enc.n_var == K - 2  # tau1(0) = 0 (initial) and tau1(T) = 0 (steady arrival) pinned
    P, _ = enc.decode(np.full((3, enc.n_var), 2.5))
    assert np.all(P[:, 0] == 0) and np.all(P[:, -1] == 0) and np.all(P[:, 1:-1] == 2.5)
    free = Encoding(straight, EncodingSettings("cubic_spline", n_knots=K, pin_torque_conditions=False))
    assert free.n_var == K


# batched fitness --------------------------------------------------------------------------------


def _spline_fitness(problem, seed: int, n: int):
    """(encoding, batched fitness, n random gene rows at 0.3 of their ranges) on ``problem``."""
    enc = Encoding(problem, EncodingSettings("cubic_spline", n_knots=8))
    fit = BatchFitness(problem, enc, FitnessSettings())
    Z = np.random.default_rng(seed).uniform(enc.lower, enc.upper, (n, enc.n_var)) * 0.3
    return enc, fit, Z


def test_batched_fitness_equals_one_by_one(straight):
    enc, fit, Z = _spline_fitness(straight, 3, 7)
    ev = fit.evaluate(Z)
    assert not ev.failed.any()
    for j in range(len(Z)):
        one = fit.evaluate(Z[j : j + 1])
        np.testing.assert_allclose(one.F, ev.F[j : j + 1], rtol=1e-13, atol=0)
        np.testing.assert_allclose(one.G, ev.G[j : j + 1], rtol=1e-13, atol=1e-15)
    # and against an independent path: a plain (VM) RK4Rollout and compute_metrics on it
    ro = RK4Rollout(straight.model, enc.law, fit.rollout.n_steps, compiled=False)
    for j in (0, 4):
        tr = ro(straight.x0, ev.P[j], ev.T[j])
        m = compute_metrics(straight, tr.report, tr.t)
        assert abs(float(m["objective"]) - ev.F[j, 0]) <= 1e-9 * max(1.0, abs(ev.F[j, 0]))


def test_failing_rollouts_are_flagged_and_do_not_disturb_others(straight):
    _, fit, Z = _spline_fitness(straight, 4, 6)
    good = fit.evaluate(Z)
    Zbad = Z.copy()
    Zbad[2, 1] = np.nan  # a NaN torque knot: the rollout becomes NaN
    Zbad[4, :] = 1e6  # absurd torques: the state leaves the range box (counted as failed)
    ev = fit.evaluate(Zbad)
    assert ev.failed.tolist() == [False, False, True, False, True, False]
    assert np.all(ev.F[[2, 4]] == WORST_F) and np.all(np.isfinite(ev.G))
    ok = [0, 1, 3, 5]
    np.testing.assert_allclose(ev.F[ok], good.F[ok], rtol=1e-13)
    assert fit.n_failed == 2 and fit.n_evals == 12


@pytest.mark.parametrize("shared", [False, True])
def test_terminal_repair_meets_the_end_conditions(straight, shared):
    from sphere_opt.search.repair import TerminalRepair
    from sphere_opt.search.runner import RolloutProblem

    enc = Encoding(straight, EncodingSettings("cubic_spline", n_knots=10))
    fit = BatchFitness(straight, enc, FitnessSettings())
    rep = TerminalRepair(fit, n_iter=4, shared=shared)
    assert set(rep.targets) == {"x", "v", "alpha", "alpha_dot"}  # tau1(T) = 0 is pinned
    Z = np.random.default_rng(5).uniform(enc.lower, enc.upper, (12, enc.n_var)) * 0.5
    before = np.abs(rep.residuals(Z)).max(axis=1)  # in units of eq_tol
    Z2 = rep._do(RolloutProblem(fit), Z)
    after = np.abs(rep.residuals(Z2)).max(axis=1)
    assert np.all(after <= before) and np.median(before) > 10
    assert np.all(after <= 1.0)  # every candidate within eq_tol of every terminal condition
    assert np.all(Z2 >= enc.lower) and np.all(Z2 <= enc.upper)
    assert fit.n_repair_rollouts > 0 and fit.n_evals == 0  # repairs are not counted as evaluations


def test_run_with_failing_rollouts_completes(straight):
    # max_rate 2 rad/s: many random candidates spin faster and count as failed rollouts
    res = ga.run(straight, ga.Options(**SMALL, max_rate=2.0))
    assert res.stats["generations"] == SMALL["n_gen"]
    assert 0 < res.stats["failed_fraction"] < 1
    assert res.stats["failed_rollouts"] == round(res.stats["failed_fraction"] * res.stats["evaluations"])


# determinism and a known optimum ---------------------------------------------------------------


def test_same_seed_same_result(straight):
    a = ga.run(straight, ga.Options(**SMALL, seed=5))
    b = ga.run(straight, ga.Options(**SMALL, seed=5))
    c = ga.run(straight, ga.Options(**SMALL, seed=6))
    assert np.array_equal(a.control_params, b.control_params)
    assert a.history["best"] == b.history["best"] and a.history["mean"] == b.history["mean"]
    assert a.replay_metrics["objective"] == b.replay_metrics["objective"]
    assert not np.array_equal(a.control_params, c.control_params)  # the seed matters


def test_recovers_a_known_torque_profile(straight):
    """Roll out a known 3-knot spline torque for 4 s, then ask the GA for a torque that reaches
    the same end state (x, v, alpha, alpha_dot at T). On the small-angle model the end state is
    a nearly linear function of the knots with full column rank, so the knots are the unique
    optimum. Tolerance: every knot within 0.05 N m of the truth (the end state is less
    sensitive to the knots than the knots are to it, about 0.03 N m per 1e-3), end-state error
    within 5e-3 (m, m/s, rad, rad/s)."""
    p_true = np.array([0.4, 1.2, -0.3])
    base = dataclasses.replace(
        straight,
        horizon=Horizon(4.0),
        initial={},
        terminal={},
        steady_arrival=False,
        bounds=dataclasses.replace(straight.bounds, tau=(-2.0, 2.0), tau_rate=None),
        objective=Objective(),
    )
    opts = ga.Options(pop_size=30, n_gen=150, n_runs=1, seed=1, n_knots=3, objectives=["boundary_error"], eq_tol=1e-3)
    enc = ga.encoding_for(base, opts)
    tr = RK4Rollout(base.model, enc.law, 200, compiled=False)(base.x0, p_true, 4.0)
    end = {k: float(tr.report[k][-1]) for k in ("x", "v", "alpha", "alpha_dot")}
    problem = dataclasses.replace(base, terminal=end)
    res = ga.run(problem, opts)
    assert np.max(np.abs(res.control_params - p_true)) <= 0.05, res.control_params
    assert res.replay_metrics["boundary_error"] <= 5e-3
    # and the random initial population was far from it
    assert res.history["best"][0] > 10 * res.history["best"][-1]


# interrupt, minimum time, two stages ----------------------------------------------------------


def test_interrupt_writes_a_valid_loadable_result(straight, tmp_path):
    def ctrl_c(algorithm, history):
        if len(history["best"]) == 3:
            raise KeyboardInterrupt

    res = ga.run(straight, ga.Options(pop_size=10, n_gen=50, n_runs=2), callback=ctrl_c)
    assert res.status == "interrupted" and not res.success and "interrupted" in res.message
    assert res.stats["generations"] == 3 and res.stats["n_runs"] == 1
    out = save_result(res, tmp_path / "r")
    d = strict_json(out / "result.json")
    assert d["status"] == "interrupted" and d["stats"]["generations"] == 3
    assert len(d["control_params"]) == 8 and d["replay"]["metrics"]["objective"] is not None
    h = strict_json(out / "history.json")
    assert len(h["best"]) == len(h["mean"]) == 3
    assert (out / "convergence.png").exists()


def test_a_swallowed_interrupt_stops_the_ga_at_the_next_generation(straight, tmp_path):
    """A KeyboardInterrupt raised by the command line's handler can be swallowed (inside
    CasADi's Python wrappers, a SWIG conversion catches it): the signal stays pending and the
    GA stops before its next generation, keeps its best so far, and the save is not disturbed."""
    from sphere_opt.core import interrupts

    def swallowed(algorithm, history):
        if len(history["best"]) == 3:
            try:
                signal.raise_signal(signal.SIGINT)  # the handler raises here ...
                time.sleep(0.01)
            except KeyboardInterrupt:  # ... and the exception never reaches the GA
                pass

    handlers = interrupts.install()
    interrupts.reset()
    try:
        res = ga.run(straight, ga.Options(pop_size=10, n_gen=50, n_runs=2), callback=swallowed)
        assert res.status == "interrupted" and "interrupted" in res.message
        assert res.stats["generations"] == 3 and res.stats["n_runs"] == 1
        assert not interrupts.pending()  # acted on: the save's checkpoints do not raise for it
        out = save_result(res, tmp_path / "r", figures=False)
        assert strict_json(out / "result.json")["status"] == "interrupted"
    finally:
        interrupts.uninstall(handlers)
        interrupts.reset()


def test_minimum_time_has_a_T_gene():
    problem, cfg = load_problem(PROBLEMS / "straight_time.yaml")
    opts = ga.Options(**{**(cfg.ga or {}), **SMALL})
    enc = ga.encoding_for(problem, opts)
    assert enc.gene_names[-1] == "T" and (enc.lower[-1], enc.upper[-1]) == (1.0, 15.0)
    res = ga.run(problem, opts)
    T = res.trajectory.t[-1]
    assert 1.0 <= T <= 15.0 and res.replay.t[-1] == pytest.approx(T)
    assert res.metrics["final_time"] == pytest.approx(T)
    assert {"bc:x@T", "bc:v@T", "bc:alpha@T", "bc:alpha_dot@T", "power"} <= set(res.settings["constraints"])


def test_two_stage_reports_a_pareto_set_and_table4():
    problem, cfg = load_problem(PROBLEMS / "circle_4p5_power.yaml")
    opts = ga.Options(**{**(cfg.ga or {}), "pop_size": 8, "n_gen": 2, "stage2_n_gen": 2, "n_runs": 1})
    assert opts.two_stage
    res = ga.run(problem, opts)
    assert res.stats["generations"] == 4  # 2 per stage
    pareto = res.extra["pareto"]
    assert len(pareto) >= 1 and "peak_power_sum" in res.extra["chosen_rule"]
    assert sum(p["chosen"] for p in pareto) == 1 and {"peak_power1", "peak_power2"} <= set(pareto[0])
    chosen = next(p for p in pareto if p["chosen"])
    np.testing.assert_allclose(chosen["params"], res.control_params, rtol=1e-12)
    t4 = res.extra["table4"]
    assert t4["paper"]["motor1"]["after"] == 5.2535 and set(t4["ours_replayed"]) == {"before", "after"}
    assert "stage1" in res.history and len(res.history["best"]) == 2


# options and command line ----------------------------------------------------------------------


def test_options_reject_unknown_keys_and_files_validate():
    with pytest.raises(ValidationError):
        ga.Options(popsize=20)
    with pytest.raises(ValidationError):
        ga.Options(objectives=["not_a_metric"])
    for f in sorted(PROBLEMS.glob("*.yaml")):
        cfg = load_config(f)
        if cfg.kind == "optimize":
            ga.Options.model_validate({**(cfg.ga or {}), "output_dt": cfg.output_dt})


@pytest.mark.slow
def test_cli_solve_with_ga(tmp_path):
    """One run of 20 x 60 (seed 1) meets the boundary conditions on the straight line and beats
    the paper's GA (6.11 W): the command exits 0 with a feasible, replayed result."""
    from sphere_opt.cli import main

    cfg = yaml.safe_load((PROBLEMS / "straight_power.yaml").read_text())
    cfg["ga"] = {**cfg.get("ga", {}), "pop_size": 20, "n_gen": 60, "n_runs": 1}
    cfg.pop("solver", None)
    f = tmp_path / "sp.yaml"
    f.write_text(yaml.safe_dump(cfg))
    code = main(["solve", str(f), "--solver", "ga", "--out", str(tmp_path / "o"), "--quiet"])
    d = strict_json(tmp_path / "o" / "result.json")
    assert code == 0 and d["success"] and d["status"] == "success", d["message"]
    rep = d["replay"]["metrics"]
    assert (
        rep["objective"] <= 6.11 and rep["boundary_error"] <= d["settings"]["eq_tol"]
    )  # within the GA's equality tolerance
    assert d["solver"] == "ga" and d["stats"]["evaluations"] >= 20 * 60 and d["stats"]["seed"] == 1
    assert {"wall_time_s", "failed_fraction", "generations"} <= set(d["stats"])
    assert (tmp_path / "o" / "convergence.png").exists() and (tmp_path / "o" / "history.json").exists()


# the paper budget on every problem (slow) --------------------------------------------------------

# The paper's budget on every problem, seed 1: (feasible, bound on the replayed objective). The
# bounds sit about 10 % above the values measured by benchmarks/paper_tables.py (seed 1, see
# benchmarks/results/paper_tables.json; re-measured when the runs' seeds became
# SeedSequence(seed).spawn(n_runs)) so that a regression fails; where the GA at this budget
# never finds a feasible motion the test is a strict expected failure (README, results table).
GA_EXPECT = {
    "straight_power": (True, 6.11),  # measured 5.708 W; the bound is the paper's GA figure, Table 2
    "straight_power_exact": (True, 6.3),  # measured 5.733 W
    "straight_time": (True, 6.0),  # measured 5.474 s (the paper's GA: 5.538 s)
    "straight_time_exact": (True, 6.05),  # measured 5.493 s
    "circle_3p5": (
        True,
        0.0085,
    ),  # measured RMS radial error 0.00769 m (the file's CMA-ES from the reference fit, penalty)
    "circle_4p5_offpath": (True, 3.35),  # measured RMS radial error 3.033 m
    "circle_4p5_power": (False, None),  # never holds the 0.05 m tolerance after 10 s at this budget
    "circle_3p5_paper": (True, 0.0125),  # measured RMS radial error 0.01135 m (max 0.84 % of r), CMA-ES in [0, 6]
    "circle_4p5_offpath_paper": (True, 18.0),  # measured RMS radial error 16.34 m: feasible, far off the circle
    "circle_4p5_power_paper": (False, None),
}
GA_PROBLEMS = [
    pytest.param(n, marks=pytest.mark.xfail(strict=True, reason="no feasible motion at the paper's budget"))
    if not feasible
    else n
    for n, (feasible, _) in GA_EXPECT.items()
]


@pytest.mark.slow
@pytest.mark.parametrize("name", GA_PROBLEMS)
def test_paper_budget_on_problem(name, tmp_path):
    problem, cfg = load_problem(PROBLEMS / f"{name}.yaml")
    opts = ga.Options.model_validate({**(cfg.ga or {}), "output_dt": cfg.output_dt})
    gens = opts.n_gen + ((opts.stage2_n_gen or opts.n_gen) if opts.two_stage else 0)  # both stages' generations
    assert opts.pop_size * gens * opts.n_runs == 20 * 100 * 2  # the paper's budget, however the file splits it
    res = ga.solve(problem, opts)
    assert isinstance(res, Result) and res.replay is not None
    # every generation's rollouts spent (CMA-ES stops at the last whole generation within the budget)
    assert res.stats["evaluations"] > 20 * 100 * 2 - opts.pop_size
    save_result(res, tmp_path / name)
    strict_json(tmp_path / name / "result.json")
    _, bound = GA_EXPECT[name]
    assert res.success and res.status == "success", res.message  # feasible on RK4 and on the CVODES replay
    assert bound is None or res.replay_metrics["objective"] <= bound, (res.replay_metrics["objective"], bound)

"""The shooting solver: exact derivatives, the GA's family, the metrics' definitions, quality."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from sphere_opt.core.metrics import compute_metrics
from sphere_opt.core.problem import Objective
from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.solvers import shooting

ROOT = Path(__file__).resolve().parents[1]


def _load(name: str):
    return load_problem(ROOT / "problems" / f"{name}.yaml")


def circle_radial():
    """circle_3p5 with the radial error, once around, objective the largest error."""
    p, cfg = _load("circle_3p5")
    return dataclasses.replace(
        p,
        path=dataclasses.replace(p.path, error="radial", sweep=True),
        objective=dataclasses.replace(p.objective, path_measure="max"),
    ), cfg


def _fd_check(nlp, w, rng, h=1e-6):
    """Largest relative mismatch of the constraint Jacobian and objective gradient against
    central differences along random directions."""
    wm = ca.MX.sym("w", nlp.n_w)
    J = ca.Function("J", [wm], [ca.jacobian(nlp.g_fn(wm), wm), ca.gradient(nlp.f_fn(wm), wm)])
    Jg, gf = (np.asarray(v) for v in J(w))
    worst = 0.0
    for _ in range(3):
        d = rng.standard_normal(nlp.n_w)
        d[nlp.n_z + nlp.n_S :] = 0.0  # epigraph variables enter linearly
        dg = (np.asarray(nlp.g_fn(w + h * d)) - np.asarray(nlp.g_fn(w - h * d))).ravel() / (2 * h)
        df = float((nlp.f_fn(w + h * d) - nlp.f_fn(w - h * d)) / (2 * h))
        ad, adf = Jg @ d, float(gf.ravel() @ d)
        worst = max(worst, np.max(np.abs(ad - dg)) / (np.max(np.abs(ad)) + 1e-8), abs(adf - df) / (abs(adf) + 1e-8))
    return worst


@pytest.mark.parametrize("integrator,segments", [("rk4", 1), ("rk4", 3), ("cvodes", 2)])
def test_gradients_match_finite_differences(integrator, segments):
    p, cfg = _load("straight_power")
    _, opts = solver_options(cfg, "shooting")
    opts = opts.model_copy(
        update={
            "dt": 0.05,
            "integrator": integrator,
            "segments": segments,
            "compiled": False,
            "rtol": 1e-10,
            "atol": 1e-12,
        }
    )
    nlp, _, _ = shooting.nlp_for(p, opts)
    rng = np.random.default_rng(0)
    z = nlp.enc.lower + rng.uniform(0.3, 0.7, nlp.n_z) * (nlp.enc.upper - nlp.enc.lower)
    w = nlp.initial_w(z)
    w[nlp.n_z : nlp.n_z + nlp.n_S] += 1e-3 * rng.standard_normal(nlp.n_S)  # off the continuity
    # CVODES is adaptive: a larger difference step keeps its error (rtol 1e-10) out of the quotient
    assert _fd_check(nlp, w, rng, h=1e-6 if integrator == "rk4" else 1e-4) < 1e-5


def test_family_is_the_ga_sections():
    _, cfg = _load("straight_power")
    _, opts = solver_options(cfg, "shooting")
    assert (opts.profile, opts.n_knots) == ("cubic_spline", 10)
    _, cfg = _load("circle_3p5")
    _, opts = solver_options(cfg, "shooting")
    assert opts.profile == "three_piece" and opts.min_knot_gap == 0.5


def test_decode_matches_the_ga_encoding():
    """The NLP's symbolic decode is the GA encoding's (fractions) decode."""
    p, _ = circle_radial()
    opts = shooting.Options(profile="three_piece", compiled=False, dt=0.5)
    enc = shooting.encoding_for(p, opts)
    from sphere_opt.nlp.shooting import decode_sym

    z = ca.MX.sym("z", enc.n_var)
    F = ca.Function("d", [z], list(decode_sym(enc, z)))
    Z = enc.lower + np.random.default_rng(1).uniform(size=(5, enc.n_var)) * (enc.upper - enc.lower)
    P, T = enc.decode(Z)
    for i in range(5):
        pi, Ti = F(Z[i])
        np.testing.assert_allclose(np.asarray(pi).ravel(), P[i], rtol=0, atol=1e-12)
        assert float(Ti) == T[i]


@pytest.fixture(scope="module")
def straight_result():
    p, cfg = _load("straight_power")
    _, opts = solver_options(cfg, "shooting")
    return p, shooting.solve(p, opts.model_copy(update={"n_starts": 2, "dt": 0.05, "compiled": False}))


def test_objective_is_the_metric_on_the_grid(straight_result):
    """The epigraph is tight: the NLP objective equals compute_metrics' peak power on its grid,
    and the grid motion meets the constraints as metrics.py measures them."""
    p, res = straight_result
    assert res.success, res.message
    m = compute_metrics(p, res.trajectory.report, res.trajectory.t)
    assert abs(float(m["objective"]) - res.metrics_override["objective"]) <= 1e-6 * float(m["objective"]) + 1e-9
    assert float(m["constraint_violation"]) < 1e-5
    assert res.stats["rollouts"] > 0 and res.stats["spread"]["converged"] >= 1


def test_least_squares_meets_ipopt_on_a_sum_of_squares():
    """method least_squares (penalised Gauss-Newton) finds IPOPT's optimum of a sum-of-squares
    objective (straight_power with the effort as its objective), its constraints met; ``auto``
    picks it for such objectives and IPOPT for a peak."""
    p, cfg = _load("straight_power")
    _, opts = solver_options(cfg, "shooting")
    o = opts.model_copy(update={"n_starts": 0, "dt": 0.05, "compiled": False})
    assert shooting.method_of(shooting.nlp_for(p, o)[0], o) == "ipopt"
    q = dataclasses.replace(p, objective=Objective(effort=1.0))
    assert shooting.method_of(shooting.nlp_for(q, o)[0], o) == "least_squares"
    z0 = np.full(shooting.nlp_for(q, o)[0].n_z, 1.0)
    a = shooting.solve_start(q, o.model_copy(update={"method": "least_squares"}), z0)
    b = shooting.solve_start(q, o.model_copy(update={"method": "ipopt"}), z0)
    assert a["status"] == "Least_Squares_Converged" and b["status"] == "Solve_Succeeded", (a["status"], b["status"])
    assert a["grid_violation"] < 1e-6
    assert a["evals"]["n_call_nlp_f"] > 0 and a["evals"]["n_call_nlp_grad_f"] > 0
    assert abs(a["objective"] - b["objective"]) <= 1e-3 * b["objective"], (a["objective"], b["objective"])


@pytest.mark.slow
def test_fine_spline_comes_within_2pct_of_collocation():
    from sphere_opt.solvers import solve

    p, cfg = _load("straight_power")
    col = solve(p, "collocation", solver_options(cfg, "collocation")[1])
    assert col.success
    _, opts = solver_options(cfg, "shooting")
    # K = 40 from the reference start alone: IPOPT with the exact Hessian (hessian auto, a peak
    # objective) converges in 27 iterations; the replay crosses the slew bound between grid points
    # and one back-off round plans inside it (measured 4.677 W against 4.617 W). With L-BFGS it
    # stopped at its iteration limit (444 s).
    res = shooting.solve(p, opts.model_copy(update={"profile": "cubic_spline", "n_knots": 40, "n_starts": 0}))
    assert res.success, res.message
    ours, ref = res.replay_metrics["objective"], col.replay_metrics["objective"]
    assert ours <= 1.02 * ref, (ours, ref)


@pytest.mark.slow
def test_circle_ceiling_is_replayed_and_agrees():
    """The ceiling benchmarks/spline_ceiling.py reports on circle_3p5 (radial error, RMS
    objective; the best successful shooting row): its spline, replayed by CVODES, gives the
    reported objective and largest error, within the issue's 0.3 % of the radius, once around;
    and the RK4 grid motion the shooting solver optimised (the file's step) agrees with the
    replay (1 cm)."""
    import json

    from sphere_opt.dynamics.simulate import simulate_cvodes

    rows = json.loads((ROOT / "benchmarks" / "results" / "spline_ceiling.json").read_text())
    ok = [
        r
        for r in rows["results"].get("circle_3p5", {}).get("rows", [])
        if r["solver"].startswith("shooting") and r["success"]
    ]
    assert ok, "spline_ceiling.json has no successful circle_3p5 shooting row"
    row = min(ok, key=lambda r: r["objective"])
    p, cfg = _load("circle_3p5")
    _, opts = solver_options(cfg, "shooting")
    nlp, _, _ = shooting.nlp_for(p, opts.model_copy(update={"compiled": False}))
    params = np.asarray(row["params"])
    rep = simulate_cvodes(p.model, nlp.enc.law, params, 30.0, p.x0, 0.02, 1e-9, 1e-11)
    m = compute_metrics(p, rep.report, rep.t)
    assert abs(float(m["max_path_error_pct"]) - row["max_path_error_pct"]) < 1e-6 * max(row["max_path_error_pct"], 1.0)
    assert abs(float(m["objective"]) - row["objective"]) < 1e-6 * max(row["objective"], 1e-3)
    assert float(m["max_path_error_pct"]) < 0.3
    # once around: within the GA's sweep_tol (0.05 rad, met on the RK4 grid) plus a floor for the
    # replay's difference from the grid motion (measured 4e-6 rad)
    assert abs(float(m["swept_angle"]) - row["swept_angle"]) < 1e-6
    assert abs(float(m["swept_angle"]) - 2 * np.pi) < 0.05 + 1e-3
    assert np.max(np.abs(rep.u)) <= 6.0 + 1e-9
    z = nlp.enc.encode(params[None, :])[0]
    grid = shooting.grid_trajectory(nlp, nlp.initial_w(z))
    g = compute_metrics(p, grid.report, grid.t)
    assert abs(float(g["max_path_error"]) - float(m["max_path_error"])) < 0.01


def test_friction_cone_is_refused_with_one_line(tmp_path):
    """The shooting NLP does not carry the friction cone: a problem with bounds.friction gets a
    one-line error and a non-zero exit, not a solve that silently drops the constraint."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphere_opt",
            "solve",
            str(root / "problems" / "straight_power.yaml"),
            "--solver",
            "shooting",
            "--set",
            "bounds.friction=0.3",
            "--out",
            str(tmp_path / "out"),
            "--quiet",
            "--no-figures",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode != 0
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "friction" in lines[0], run.stderr
    assert "Traceback" not in run.stderr


def test_a_start_whose_rollout_is_not_finite_ranks_last():
    """_rank: converged first, then the least violation; NaN violations (a diverged rollout)
    and NaN objectives rank after every finite start."""
    nan = float("nan")
    starts = [
        {"status": "Invalid_Number_Detected", "objective": None, "grid_violation": nan},
        {"status": "Infeasible_Penalty_Solution", "objective": 2.0, "grid_violation": 3.0},
        {"status": "Least_Squares_Converged", "objective": nan, "grid_violation": 0.0},
        {"status": "Least_Squares_Converged", "objective": 5.0, "grid_violation": 0.0},
    ]
    order = sorted(range(4), key=lambda i: shooting.rank(starts[i]))
    assert order[0] == 3 and order[-1] == 0 and order.index(1) < order.index(0)


def test_starts_reference_first_then_the_radius_box():
    """Given no guess, the first start is the family fitted to the model's reference motion
    (on the full model at rest: zero torque genes); the Latin-hypercube starts lie within
    start_radius of the gene box's half-widths about it, and over the whole box at radius 1."""
    p, cfg = _load("circle_3p5")
    _, opts = solver_options(cfg, "shooting")
    o = opts.model_copy(update={"n_starts": 6, "start_radius": 0.1})
    enc = shooting.encoding_for(p, o)
    Z, n_guess = shooting.starting_genes(enc, o, shooting.reference_guess(p))
    assert n_guess == 1 and Z.shape == (7, enc.n_var)
    P, _ = enc.decode(Z[:1])
    u = enc.law.evaluate(np.linspace(0, 30, 61), P[0], 30.0)
    assert np.max(np.abs(u)) < 1e-6  # the reference motion's torques are zero on the full model
    half = 0.5 * (enc.upper - enc.lower)
    assert np.all(np.abs(Z[1:] - Z[0]) <= 0.1 * half + 1e-12)
    assert np.all((Z >= enc.lower) & (Z <= enc.upper))
    Zb, _ = shooting.starting_genes(enc, o.model_copy(update={"start_radius": 1.0}), shooting.reference_guess(p))
    assert np.max(np.abs(Zb[1:] - Zb[0]) / half) > 0.5  # the whole box


def test_least_squares_budget_is_per_start():
    """max_iter bounds a least-squares start's residual evaluations over all its penalty
    rounds (an infeasible start must not cost rounds x max_iter)."""
    from sphere_opt.nlp.least_squares import PenalisedLeastSquares

    p, cfg = _load("straight_power")
    q = dataclasses.replace(p, objective=Objective(effort=1.0))
    _, opts = solver_options(cfg, "shooting")
    o = opts.model_copy(update={"n_starts": 0, "dt": 0.05, "compiled": False})
    nlp = shooting.nlp_for(q, o)[0]
    out = PenalisedLeastSquares(nlp).solve(np.full(nlp.n_z, 1.0), rho0=1e-6, max_nfev=7, viol_tol=1e-12)
    assert out["nfev"] <= 7


@pytest.mark.slow
def test_cli_shooting_alone_follows_the_circle(tmp_path):
    """``solve circle_3p5.yaml --solver shooting`` with the file's own starts (the reference
    start and its Latin-hypercube neighbours, no solver's result as a guess) succeeds, replays
    below the issue's 0.5 % of the radius once around, within the torque bounds."""
    import json
    import subprocess
    import sys

    out = tmp_path / "out"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphere_opt",
            "solve",
            str(ROOT / "problems" / "circle_3p5.yaml"),
            "--solver",
            "shooting",
            "--out",
            str(out),
            "--quiet",
            "--no-figures",
        ],
        capture_output=True,
        text=True,
        timeout=1200,
    )
    assert run.returncode == 0, run.stderr
    res = json.loads((out / "result.json").read_text())
    m = res["replay"]["metrics"]
    assert res["success"] and m["max_path_error_pct"] < 0.5, (res["message"], m["max_path_error_pct"])
    assert abs(m["swept_angle"] - 2 * np.pi) < 1e-3 + 0.05
    assert m["constraint_violation"] < 0.05

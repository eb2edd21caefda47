"""Tests of the collocation solver (direct collocation + IPOPT, replayed through CVODES).

The default tests are fast (planar models, a few seconds in all); the full-model circle runs and
the CLI runs of every shipped optimize problem are marked ``slow``. Every tolerance is stated
next to its assertion.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import scipy.linalg as sla
from pydantic import ValidationError

from sphere_opt.cli import main as cli_main
from sphere_opt.core.guess import along_path
from sphere_opt.core.problem import Bounds, Horizon, Objective, Problem
from sphere_opt.io.config import load_config, load_problem, solver_options, variant_base
from sphere_opt.models import planar_small_angle
from sphere_opt.models.base import named_function
from sphere_opt.models.rolling import rolling_states
from sphere_opt.nlp.structure import structure_of
from sphere_opt.solvers import collocation as colloc
from sphere_opt.solvers import solve

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
OPTIMIZE = sorted(p.stem for p in PROBLEMS.glob("*.yaml") if load_config(p).kind == "optimize")
PLANAR = ["straight_power", "straight_power_exact", "straight_time", "straight_time_exact"]
FULL = [n for n in OPTIMIZE if n not in PLANAR]  # the circles and their paper-faithful variants, the reconfigurations
ON_A_PATH = [n for n in OPTIMIZE if load_config(PROBLEMS / f"{n}.yaml").path is not None]  # metrics of a path
# Keys both `metrics` and `replay.metrics` must carry (issue 3).
KEYS = ("objective", "final_time", "boundary_error", "peak_power_sum")
PATH_KEYS = ("max_path_error", "max_path_error_pct")


def load(name):
    return load_problem(PROBLEMS / f"{name}.yaml")


def solve_file(name, **override):
    """Solve a shipped problem with its own collocation section, plus overrides."""
    problem, cfg = load(name)
    _, opts = solver_options(cfg, "collocation")
    return solve(problem, "collocation", opts.model_copy(update=override))


# --- building blocks -------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["legendre", "radau"])
@pytest.mark.parametrize("d", [1, 2, 3, 4])
def test_scheme_integrates_polynomials(name, d):
    """C differentiates and B integrates the interpolating polynomial exactly (to 1e-12)."""
    problem, _ = load("straight_time")
    s = structure_of(problem, name, d, 4, "explicit", "local", {})
    nodes = np.concatenate([[0.0], s.tau])
    y = nodes**d  # a degree-d polynomial, represented exactly
    assert np.allclose(y @ s.C, d * s.tau ** (d - 1), atol=1e-12)
    assert abs(y @ s.D - 1.0) < 1e-12
    assert abs(s.B @ s.tau**d - 1 / (d + 1)) < 1e-12


def test_full_model_guess_rolls_with_pendulum_down():
    """The interpolated full-model guess is kinematically consistent: the rolling kinematics
    hold (residual of the implicit model's kinematic rows < 0.5 % of the speed scale) and the
    pendulum hangs straight down (horizontal offset < 1e-5 m); both limits allow for the linear
    interpolation between the guess's 5 ms samples."""
    problem, _ = load("circle_3p5")
    m = problem.model
    g = along_path(problem)
    t = np.linspace(0.5, 29.5, 400)
    X = g.x(t)
    Xd = (g.x(t + 1e-5) - g.x(t - 1e-5)) / 2e-5
    res = np.asarray(m.implicit.map(t.size)(X, np.zeros((2, t.size)), Xd))
    assert np.max(np.abs(res[:8])) < 5e-3 * max(1.0, np.max(np.abs(X[8:11])))
    rep = m.evaluate_report(X, np.zeros((2, t.size)))
    assert np.max(np.hypot(rep["pend_dx"], rep["pend_dy"])) < 1e-5
    # the shell really turns: about 22 m / (2 pi 0.5 m) = 7 revolutions of rolling
    assert rep["v"].max() > 0.5


def test_rolling_states_straight_line():
    """Rolling along +x at 1 m/s: wy = v/Rs, the shell turns about y, lam = -theta winds."""
    problem, _ = load("circle_3p5")
    t = np.linspace(0, 2, 2001)
    pos = np.vstack([t, 0 * t])
    X = rolling_states(problem.model, t, pos, np.array([1.0, 0, 0, 0]))
    Rs = problem.model.params.Rs
    assert np.allclose(X[9], 1 / Rs, atol=1e-9)  # wy [rad/s]
    assert abs(X[6, -1] + 2 / Rs) < 1e-6  # lam = -(rolled angle) keeps the pendulum down [rad]
    assert np.allclose(X[7], 0, atol=1e-9)


def test_rolling_states_are_the_quaternion_helpers_step_by_step():
    """The attitude and the pendulum angles equal those of rotations.quat_mul_np and quat_matrix_np
    applied point by point (the plain form, 10x slower), to rounding, on a circle with the spin.
    Not to the bit: quat_mul_np's dot product and cross product may round differently from
    rolling_states' float arithmetic on another CPU (measured: 1.2e-15 on an AMD EPYC); 1e-12
    is 1000x that, and the increments multiplied in the wrong order miss by far more."""
    from sphere_opt.models.rolling import ground_reference, heading_rate
    from sphere_opt.models.rotations import quat_matrix_np, quat_mul_np

    problem, _ = load("circle_4p5_power")
    t = np.linspace(0, problem.horizon.T, 1501)
    pos = ground_reference(np.zeros(2), problem.path, problem.horizon.T, t)
    q0 = np.array([0.9, 0.1, 0.3, 0.2])
    X = rolling_states(problem.model, t, pos, q0)
    v = np.gradient(pos, t, axis=1)
    Rs = problem.model.params.Rs
    omega = np.vstack([-v[1] / Rs, v[0] / Rs, heading_rate(t, v)])

    def attitude(step):
        Q = [q0 / np.linalg.norm(q0)]
        for i in range(t.size - 1):
            w = 0.5 * (omega[:, i] + omega[:, i + 1]) * (t[i + 1] - t[i])
            a = np.linalg.norm(w)
            dq = np.concatenate([[np.cos(a / 2)], np.sin(a / 2) * w / a]) if a > 1e-15 else np.array([1.0, 0, 0, 0])
            Q.append(step(dq, Q[-1]))
        return np.array(Q).T

    def close(a, b):  # 1e-12 relative to the row's size (quaternion entries are at most 1)
        return np.allclose(a, b, rtol=1e-12, atol=1e-12 * max(1.0, np.max(np.abs(b))))

    Q = attitude(quat_mul_np)  # q <- dq q: the world-axes increment on the left
    up = np.array([quat_matrix_np(q).T @ np.array([0.0, 0.0, 1.0]) for q in Q.T]).T
    assert close(X[2:6], Q), np.max(np.abs(X[2:6] - Q))
    assert close(X[6], np.unwrap(np.arctan2(up[0], up[2]))), np.max(np.abs(X[6] - np.unwrap(np.arctan2(up[0], up[2]))))
    assert close(X[7], -np.arcsin(np.clip(up[1], -1, 1))), np.max(np.abs(X[7] + np.arcsin(np.clip(up[1], -1, 1))))
    assert np.ptp(X[6]) > 1.0  # the pendulum angle really winds
    wrong = attitude(lambda dq, q: quat_mul_np(q, dq))  # q <- q dq, the shell-axes order
    assert np.max(np.abs(X[2:6] - wrong)) > 1e-3  # the tolerance tells the order apart


def test_options_forbid_unknown_keys_and_accept_output_dt():
    assert colloc.Options.model_validate({"output_dt": 0.01}).output_dt == 0.01
    with pytest.raises(ValidationError):
        colloc.Options.model_validate({"intervalz": 10})


def test_every_optimize_file_has_a_valid_collocation_section():
    assert set(PLANAR) <= set(OPTIMIZE) and {"circle_3p5", "circle_4p5_offpath", "circle_4p5_power"} <= set(FULL)
    for name in OPTIMIZE:
        _, cfg = load(name)
        if cfg.collocation is not None:  # none: the defaults (csv_path)
            colloc.Options.model_validate({**cfg.collocation, "output_dt": 0.02})


# --- straight line: replay, convergence, agreement ---------------------------------------------


@pytest.mark.parametrize("name", PLANAR)
def test_planar_problem_replays(name):
    """Every planar problem converges and its CVODES replay agrees: replayed boundary error
    < 1e-3 (m, m/s, rad, rad/s or N m), replayed objective within 1 % of the NLP's, the power
    cap (straight_time) exceeded by < 1 % between collocation points, the slew limit by < 1e-6."""
    r = solve_file(name)
    assert r.success, r.message
    m, rm = r.metrics, r.replay_metrics
    for k in KEYS:
        assert k in m and k in rm
    assert rm["boundary_error"] < 1e-3
    assert abs(rm["objective"] - m["objective"]) <= 0.01 * m["objective"]
    if r.problem.bounds.power is not None:
        assert rm["peak_power1"] <= 1.01 * r.problem.bounds.power
    assert np.max(np.abs(np.diff(r.replay.u[0]) / np.diff(r.replay.t))) <= r.problem.bounds.tau_rate + 1e-6


def test_mesh_convergence_straight_power():
    """The optimum of straight_power settles as N doubles (35, 70, 140): successive changes
    shrink, and the N = 140 optimum is within 0.5 % of the Richardson estimate of the limit."""
    J = np.array([solve_file("straight_power", intervals=n).metrics["objective"] for n in (35, 70, 140)])
    d1, d2 = J[0] - J[1], J[1] - J[2]
    assert abs(d2) < abs(d1)
    p = np.log2(abs(d1 / d2))  # observed order
    J_inf = J[2] - d2 / (2**p - 1)
    print(
        f"straight_power peak power: N=35,70,140 -> {J.round(5).tolist()} W; order {p:.2f}; "
        f"Richardson limit {J_inf:.5f} W"
    )
    assert 0.5 < p < 4
    assert abs(J[2] - J_inf) / J_inf < 0.005


def test_degree_and_scheme_agree_straight_power():
    """Radau d = 3, Radau d = 2 and Legendre d = 3 at N = 100 agree on straight_power's optimum
    within 0.5 %."""
    vals = {
        (s, d): solve_file("straight_power", intervals=100, scheme=s, degree=d).metrics["objective"]
        for s, d in (("radau", 3), ("radau", 2), ("legendre", 3))
    }
    ref = vals[("radau", 3)]
    for key, v in vals.items():
        assert abs(v - ref) / ref < 0.005, (key, v, ref)


def test_check_points_keep_the_peak_from_bulging():
    """A minimised peak bulges between collocation points: at N = 60 the replayed peak power of
    straight_power exceeds the NLP's by > 0.1 %; with 3 check points per interval by < 0.05 %."""
    plain = solve_file("straight_power", intervals=60)
    checked = solve_file("straight_power", intervals=60, check_points=3)
    gap = lambda r: r.replay_metrics["objective"] / r.metrics["objective"] - 1  # noqa: E731
    assert gap(plain) > 1e-3
    assert abs(gap(checked)) < 5e-4


def test_implicit_and_explicit_dynamics_agree():
    """Collocating model.implicit or model.ode gives the same optimum (to 1e-6 relative)."""
    a = solve_file("straight_power_exact", dynamics="implicit").metrics["objective"]
    b = solve_file("straight_power_exact", dynamics="explicit").metrics["objective"]
    assert abs(a - b) / b < 1e-6


# --- a known optimum: minimum effort on the linearised small-angle model ------------------------


def linear_model():
    """The small-angle planar model linearised about rest (it drops eq 37's alpha_dot^2 alpha)."""
    m = planar_small_angle()
    x, u, xd = ca.SX.sym("x", 4), ca.SX.sym("u", 1), ca.SX.sym("xdot", 4)
    f = m.ode(x, u)
    A = np.asarray(ca.Function("A", [x, u], [ca.jacobian(f, x)])(np.zeros(4), 0))
    B = np.asarray(ca.Function("B", [x, u], [ca.jacobian(f, u)])(np.zeros(4), 0))
    lin = ca.mtimes(ca.DM(A), x) + ca.mtimes(ca.DM(B), u)
    return (
        dataclasses.replace(
            m,
            name="planar_linear",
            ode=named_function("ode", {"x": x, "u": u}, {"xdot": lin}),
            implicit=named_function("implicit", {"x": x, "u": u, "xdot": xd}, {"res": xd - lin}),
        ),
        A,
        B,
    )


def test_minimum_effort_matches_closed_form():
    """Minimum int M^2 dt from rest to (x, v, alpha, alpha_dot) = (1 m, 0.5 m/s, 0, 0) in 4 s on
    the linear model. With piecewise-constant torque on N intervals the exact optimum is
    J = h d^T (G G^T)^-1 d (G the zero-order-hold reachability matrix); the NLP matches it to
    1e-6 relative, and the continuous optimum d^T Wc^-1 d (controllability Gramian) to 2 %."""
    model, A, B = linear_model()
    T, N = 4.0, 40
    Rs = model.params.Rs
    problem = Problem(
        name="lq",
        model=model,
        x0=np.zeros(4),
        horizon=Horizon(T),
        terminal={"x": 1.0, "v": 0.5, "alpha": 0.0, "alpha_dot": 0.0},
        bounds=Bounds(tau=(-100.0, 100.0)),
        objective=Objective(effort=1.0),
    )
    r = solve(problem, "collocation", {"intervals": N})
    assert r.success, r.message
    d = np.array([-1.0 / Rs, 0.0, -0.5 / Rs, 0.0])  # target state
    h = T / N
    E = sla.expm(np.block([[A, B], [np.zeros((1, 5))]]) * h)
    Ad, Bd = E[:4, :4], E[:4, 4:]
    G = np.hstack([np.linalg.matrix_power(Ad, N - 1 - k) @ Bd for k in range(N)])
    J_zoh = h * d @ np.linalg.solve(G @ G.T, d)
    u_zoh = G.T @ np.linalg.solve(G @ G.T, d)
    s = np.linspace(0, T, 4001)
    Wc = np.trapezoid([sla.expm(A * si) @ B @ B.T @ sla.expm(A * si).T for si in s], s, axis=0)
    J_cont = d @ np.linalg.solve(Wc, d)
    J = r.metrics["objective"]
    assert abs(J - J_zoh) / J_zoh < 1e-6
    assert np.max(np.abs(r.control_params - u_zoh)) < 1e-4 * np.max(np.abs(u_zoh))
    assert abs(J_zoh - J_cont) / J_cont < 0.02 and J_zoh >= J_cont


def test_path_measures_max_and_rms_are_each_optimal():
    """Tracking a reference point moving uniformly from 0 to 5 m along a line in 7 s (planar
    model, terminal conditions of straight_power): the max-error solution (epigraph) has the
    smaller max error, the RMS solution the smaller RMS error (each by > 1e-4 m)."""
    from sphere_opt.core.paths import Polyline
    from sphere_opt.core.problem import PathSpec

    base, _ = load("straight_power")
    spec = PathSpec(Polyline(((0.0, 0.0), (5.0, 0.0))), error="reference", sweep=False)
    out = {}
    for measure in ("max", "rms"):
        pr = dataclasses.replace(base, path=spec, objective=Objective(path_error=1.0, path_measure=measure))
        r = solve(pr, "collocation", {"intervals": 60})
        assert r.success, r.message
        out[measure] = r.metrics
        assert (
            abs(r.metrics["objective"] - r.metrics[f"{measure}_path_error" if measure == "rms" else "max_path_error"])
            < 1e-3 * r.metrics["objective"] + 1e-6
        )
    assert out["max"]["max_path_error"] < out["rms"]["max_path_error"] - 1e-4
    assert out["rms"]["rms_path_error"] < out["max"]["rms_path_error"] - 1e-4


# --- reuse, reproducibility, guesses -----------------------------------------------------------


def test_second_solve_with_other_numbers_reuses_the_nlp():
    """straight_time with the power cap raised from 6.604 W to 8 W reuses the built NLP (no
    build, same Transcription) and, with a looser cap, finishes sooner."""
    problem, cfg = load("straight_time")
    _, opts = solver_options(cfg, "collocation")
    r1 = solve(problem, "collocation", opts)
    n_built = colloc.CACHE.builds
    looser = dataclasses.replace(problem, bounds=dataclasses.replace(problem.bounds, power=8.0))
    r2 = solve(looser, "collocation", opts)
    assert colloc.CACHE.builds == n_built
    assert r2.stats["nlp_built"] is False and r2.stats["build_time_s"] == 0.0
    assert r1.success and r2.success
    assert r2.metrics["final_time"] < r1.metrics["final_time"] - 0.05
    assert r2.metrics["peak_power"] <= 8.0 + 1e-6


def test_iteration_count_is_reproducible():
    """Two solves of the same problem give the same IPOPT iteration count and objective."""
    a, b = solve_file("straight_power"), solve_file("straight_power")
    assert a.stats["iterations"] == b.stats["iterations"]
    assert a.metrics["objective"] == b.metrics["objective"]
    assert a.settings["ipopt_options"]["linear_solver"] == "mumps"


def test_warm_start_from_a_result():
    """A Result passed as `guess` (what the hybrid GA -> collocation does) is used: the warm
    solve reaches the same optimum (1e-6 relative) in fewer iterations; a collocation result of
    the same NLP gives its own primal-dual point (``tests/test_restart.py``)."""
    problem, cfg = load("straight_time")
    _, opts = solver_options(cfg, "collocation")
    opts = opts.model_copy(update={"back_off": 0})  # one NLP, no re-solve with a margin on the cap
    cold = solve(problem, "collocation", opts)
    warm = solve(problem, "collocation", opts, guess=cold)
    assert warm.stats["guess"] == "solution"
    assert abs(warm.metrics["objective"] - cold.metrics["objective"]) / cold.metrics["objective"] < 1e-6
    assert warm.stats["iterations"] < cold.stats["iterations"]


def test_warm_up_stages_reach_the_same_optimum():
    """Mesh sequencing: a coarse warm-up stage (N = 25) then the file's N = 100 reaches the
    optimum of the cold N = 100 solve (1e-5 relative), records each stage, and starts the final
    solve from the stage's motion; a stage with a bad option is refused like the option itself."""
    problem, cfg = load("straight_power")
    _, opts = solver_options(cfg, "collocation")
    cold = solve(problem, "collocation", opts)
    staged = solve(problem, "collocation", opts.model_copy(update={"warm_up": ({"intervals": 25},)}))
    assert staged.success, staged.message
    assert abs(staged.metrics["objective"] - cold.metrics["objective"]) / cold.metrics["objective"] < 1e-5
    (stage,) = staged.stats["warm_up"]
    assert stage["changes"] == {"intervals": 25} and stage["status"] == "Solve_Succeeded"
    assert stage["nlp_objective"] > staged.metrics["objective"]  # the coarse mesh's peak is higher
    assert staged.stats["guess"] == "trajectory"
    assert staged.stats["iterations_total"] == staged.stats["iterations"] + stage["iterations"]
    with pytest.raises(ValueError, match="intervals"):
        colloc.Options(warm_up=[{"intervals": 1}])
    with pytest.raises(ValueError, match="nope"):
        colloc.Options(warm_up=[{"nope": 1}])


@pytest.mark.parametrize("stop_in", ["warm-up", "final"])
def test_an_interrupt_says_which_stage_it_stopped(stop_in):
    """Stopped by the callback in the warm-up stage or in the final one, the message counts that
    stage's iterations and says which stage they were (the final stage's alone would read as if
    the warm-up had not run)."""
    problem, cfg = load("straight_power")
    _, opts = solver_options(cfg, "collocation")
    starts = []

    def stop(progress):
        starts.append(progress.iteration == 0)
        return (sum(starts) == 1 if stop_in == "warm-up" else sum(starts) == 2) and progress.iteration >= 3

    res = solve(problem, "collocation", opts.model_copy(update={"warm_up": ({"intervals": 25},)}), callback=stop)
    assert res.status == "interrupted" and not res.success
    where = "of warm-up stage 1 of 1" if stop_in == "warm-up" else "of the final stage, after 1 warm-up stage"
    assert f"after 3 IPOPT iterations {where}, not replayed" in res.message, res.message


# --- failure paths -----------------------------------------------------------------------------


def infeasible_problem():
    problem, _ = load("straight_power")
    return dataclasses.replace(problem, bounds=dataclasses.replace(problem.bounds, tau=(-0.1, 0.1)))


def test_infeasible_problem_reports_status_and_constraints():
    """|M| <= 0.1 N m cannot reach 5 m at 1.5 m/s in 7 s: success False, IPOPT's status, and
    the message names the constraint groups that cannot be met together (feasibility checks)."""
    r = solve(infeasible_problem(), "collocation", {"intervals": 60})
    assert not r.success
    assert r.solver_status in (
        "Infeasible_Problem_Detected",
        "Restoration_Failed",
        "Maximum_Iterations_Exceeded",
        "Local_Infeasibility",
    )
    assert r.status in ("infeasible", "failed")
    assert r.solver_status in r.message
    assert "the terminal conditions" in r.message and "the torque bound [-0.1, 0.1] N m" in r.message
    assert "dynamics" not in r.message


def test_cli_infeasible_problem_one_line_error(tmp_path):
    """Through the CLI the infeasible problem exits non-zero with one line, no traceback."""
    text = (PROBLEMS / "straight_power.yaml").read_text().replace("tau: [-6.0, 6.0]", "tau: [-0.1, 0.1]")
    assert "tau: [-0.1, 0.1]" in text
    f = tmp_path / "straight_power_weak.yaml"
    f.write_text(text)
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphere_opt",
            "solve",
            str(f),
            "--solver",
            "collocation",
            "--quiet",
            "--no-figures",
            "--out",
            str(tmp_path / "out"),
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "Traceback" not in proc.stderr
    assert "collocation failed" in lines[0]
    assert (tmp_path / "out" / "result.json").exists()


def test_replay_disagreement_is_flagged():
    """A replay tolerance tighter than the collocation error marks the result failed and says
    so (the replay objective of straight_power differs from the NLP's by ~0.2 % at N = 60)."""
    r = solve_file("straight_power", intervals=60, replay_objective_rtol=1e-6)
    assert r.solver_status == "Solve_Succeeded" and r.status == "replay_disagrees" and not r.success
    assert "replay disagrees" in r.message and "objective" in r.message


# --- shipped problems end to end (slow) --------------------------------------------------------


def check_result_folder(out: Path, has_path: bool) -> dict:
    d = json.loads((out / "result.json").read_text())
    for sect in (d["metrics"], d["replay"]["metrics"]):
        for k in KEYS + (PATH_KEYS if has_path else ()):
            assert k in sect and sect[k] is not None, k
    assert (out / "trajectory.csv").exists() and (out / "trajectory_solver.csv").exists()
    assert d["settings"]["ipopt_options"]["linear_solver"] == "mumps"
    return d


# The *_paper variants exist for the paper-faithful GA (solver: ga, the paper's [0, 6] N m
# bounds); collocation's yardstick is their base problem.
COLLOCATION_E2E = [n for n in OPTIMIZE if variant_base(PROBLEMS / f"{n}.yaml") is None]


@pytest.mark.slow
@pytest.mark.parametrize("name", COLLOCATION_E2E)
def test_cli_solves_every_optimize_problem(name, tmp_path):
    """`python -m sphere_opt solve --solver collocation` on every shipped optimize problem: exit
    0, the result folder with the metrics of issue 3 in both `metrics` and `replay.metrics`, and
    the replay within the stated tolerances: boundary error < 1e-3, objective within 1e-3 + 2 %, max path
    error within 2 cm of the NLP's, the once-around sweep within 0.05 rad of 2 pi, and the path
    tolerance after the join time exceeded by < 1 cm."""
    out = tmp_path / name
    rc = cli_main(["solve", str(PROBLEMS / f"{name}.yaml"), "--solver", "collocation", "--quiet", "--out", str(out)])
    d = check_result_folder(out, has_path=name in ON_A_PATH)
    assert rc == 0 and d["success"] is True, d["message"]
    assert (out / "path.png").exists()
    m, rm = d["metrics"], d["replay"]["metrics"]
    assert rm["boundary_error"] < 1e-3
    # the solver's own agreement tolerance: 1e-3 (in the objective's unit) + 2 % of it
    assert abs(rm["objective"] - m["objective"]) <= 1e-3 + 0.02 * abs(m["objective"])
    if name in ON_A_PATH:
        problem, _ = load(name)
        spec = problem.path
        assert abs(rm["max_path_error"] - m["max_path_error"]) < 0.02
        if spec.sweep:
            assert abs(rm["swept_angle"] - 2 * np.pi * spec.path.laps) < 0.05
        if spec.tolerance is not None:
            rows = np.genfromtxt(out / "trajectory.csv", delimiter=",", names=True)
            late = rows["t"] >= spec.join_time
            err = np.abs(np.hypot(rows["x"] - spec.path.center[0], rows["y"] - spec.path.center[1]) - spec.path.radius)
            assert np.max(err[late]) < spec.tolerance + 0.01

"""Physics tests of the robot models and the simulators (fast: the whole file runs in seconds).

Every test states its tolerance next to the assertion. Conventions are those of the module
docstrings of ``sphere_opt.models.full_3d`` and ``sphere_opt.models.planar``; in particular the
planar <-> full mapping theta_full = -phi, lam_full = -(alpha - phi), tau1_full = -M.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sphere_opt import load_problem
from sphere_opt.core import attitude
from sphere_opt.core.params import RobotParams
from sphere_opt.core.torques import Constant, ControlLaw, Sine
from sphere_opt.dynamics.simulate import RK4Rollout, simulate_cvodes
from sphere_opt.models import full_3d, planar_exact, planar_small_angle
from sphere_opt.models.geodesic import Leg, compose
from sphere_opt.models.planar import paper_residuals
from sphere_opt.models.rotations import quat_matrix_np

TIGHT = dict(rtol=1e-10, atol=1e-12)  # CVODES tolerances for the physics checks
SINES = ControlLaw((Sine(), Sine()))  # full model: [A, omega, phase, offset] per motor
SINE1 = ControlLaw((Sine(),))  # planar models
CONST2 = ControlLaw((Constant(), Constant()))
# two motors, different frequencies, non-zero means: a curved, non-trivial path
P_SINES = [2.0, 0.7, 0.0, 0.5, 1.0, 1.3, 0.4, 0.3]


@pytest.fixture(scope="module")
def full():
    return full_3d()


@pytest.fixture(scope="module")
def exact():
    return planar_exact()


@pytest.fixture(scope="module")
def small():
    return planar_small_angle()


def rest3d() -> np.ndarray:
    """Full-model state at rest at the origin, identity attitude."""
    x0 = np.zeros(13)
    x0[2] = 1.0
    return x0


def rel_energy_residual(tr) -> float:
    """max|E - E0 - W| / max|E| along a trajectory."""
    return tr.energy_work_residual() / np.max(np.abs(tr.report["energy"]))


# 1. energy balance -------------------------------------------------------------------------


def test_energy_balance_full_3d(full):
    tr = simulate_cvodes(full, SINES, P_SINES, 20.0, rest3d(), **TIGHT)
    assert np.max(np.abs(tr.work)) > 1.0  # the motors really do work [J]
    assert rel_energy_residual(tr) <= 1e-6


def test_energy_balance_planar_exact(exact):
    tr = simulate_cvodes(exact, SINE1, [2.0, 0.7, 0.0, 0.5], 20.0, np.zeros(4), **TIGHT)
    assert np.max(np.abs(tr.work)) > 1.0
    assert rel_energy_residual(tr) <= 1e-6


def test_implicit_residual_vanishes_on_ode(full, exact, small):
    """``implicit(x, u, ode(x, u)) = 0`` at random states (relative 1e-10)."""
    rng = np.random.default_rng(0)
    for m in (full, exact, small):
        for _ in range(5):
            x = m.normalize_state(rng.normal(size=m.nx))
            u = rng.normal(size=m.nu)
            xd = np.asarray(m.ode(x, u)).ravel()
            res = np.asarray(m.implicit(x, u, xd)).ravel()
            assert np.max(np.abs(res)) <= 1e-10 * (1 + np.max(np.abs(xd))), m.name


# 2. reduction: full model with tau2 = 0 is the exact planar model --------------------------


def test_full_reduces_to_planar(full, exact):
    T, pf = 20.0, [2.0, 0.7, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0]
    f = simulate_cvodes(full, SINES, pf, T, rest3d(), **TIGHT)
    # planar torque M = -tau1_full
    pl = simulate_cvodes(exact, SINE1, [-2.0, 0.7, 0.0, -0.5], T, np.zeros(4), **TIGHT)
    rf, rp = f.report, pl.report
    assert np.max(np.abs(rf["x"])) > 1.0  # it really rolls [m]
    assert np.max(np.abs(rf["y"])) < 1e-9
    assert np.max(np.abs(rf["xi"])) < 1e-9
    assert np.max(np.abs(f.x[[3, 5]])) < 1e-9  # quaternion stays a pure rotation about y
    assert np.max(np.abs(rf["x"] - rp["x"])) < 1e-6  # [m]
    # theta = -phi: the report's theta is asin-limited to +-90 deg, so compare it where
    # |phi| < 1.2 and compare the quaternion's rotation angle about y everywhere
    early = np.abs(rp["phi"]) < 1.2
    assert early.sum() > 10
    assert np.max(np.abs(rf["theta"][early] + rp["phi"][early])) < 1e-6
    pitch = np.unwrap(2.0 * np.arctan2(f.x[4], f.x[2]))
    assert np.max(np.abs(pitch + rp["phi"])) < 1e-6
    assert np.max(np.abs(rf["lam"] + rp["lam"])) < 1e-6  # lam = -(alpha - phi)
    assert np.max(np.abs(rf["energy"] - rp["energy"])) < 1e-6 * np.max(np.abs(rp["energy"]))


# 3. small angles ----------------------------------------------------------------------------


def test_small_angle_model_converges_to_exact(exact, small):
    gaps = []
    for s in (1.0, 0.5, 0.25):
        p = [1.0 * s, 1.0, 0.0, 0.5 * s]
        e = simulate_cvodes(exact, SINE1, p, 10.0, np.zeros(4), **TIGHT)
        a = simulate_cvodes(small, SINE1, p, 10.0, np.zeros(4), **TIGHT)
        assert np.max(np.abs(e.report["alpha"])) < 0.1  # a small motion [rad]
        gap = np.max(np.abs(e.report["x"] - a.report["x"]))
        assert 0 < gap < 1e-3 * np.max(np.abs(e.report["x"]))  # agree to 0.1 % of the travel
        gaps.append(gap)
    ratios = np.array(gaps[:-1]) / np.array(gaps[1:])
    assert np.all(ratios >= 3.0), ratios  # (expected ~8: the neglected terms are cubic)


# 4. closed form: pendulum held at a constant absolute angle ---------------------------------


def held_pendulum_closed_form(p: RobotParams, a0: float) -> tuple[float, float]:
    """(xddot [m/s^2], M [N m]) with alpha = a0 constant, from eqs (34)-(35)."""
    J = (p.Ms + p.Mp) * p.Rs**2 + p.Is
    xdd = p.Rs * p.Mp * p.g * p.l * np.sin(a0) / (J - p.Mp * p.Rs * p.l * np.cos(a0))
    return xdd, J * xdd / p.Rs


@pytest.mark.parametrize("phi_dot", [0.0, 1.7])
def test_held_pendulum_closed_form(exact, phi_dot):
    p, a0 = exact.params, 0.2
    xdd_ref, M_ref = held_pendulum_closed_form(p, a0)
    assert abs(xdd_ref - 0.611607) < 1e-6 and abs(M_ref - 6.116068) < 1e-6
    phdd, M = ca.SX.sym("phdd"), ca.SX.sym("M")
    x = ca.DM([0.3, a0, phi_dot, 0.0])  # alpha_dot = 0
    xdot = ca.vertcat(phi_dot, 0.0, phdd, 0.0)  # alpha_ddot = 0
    for res in (exact.implicit(x, M, xdot)[2:], paper_residuals(p, x, M, xdot, small_angle=False)):
        z = ca.vertcat(phdd, M)
        A = ca.Function("A", [z], [ca.jacobian(res, z)])(0)
        b = ca.Function("b", [z], [res])(0)
        sol = np.asarray(ca.solve(A, -b)).ravel()
        assert abs(-p.Rs * sol[0] - 0.611607) < 1e-6  # xddot = -Rs phi_ddot [m/s^2]
        assert abs(sol[1] - 6.116068) < 1e-6  # [N m]
        resid = ca.Function("r", [z], [res])(sol)
        assert np.max(np.abs(np.asarray(resid))) < 1e-9  # residual is linear in (phdd, M)


def test_planar_exact_satisfies_paper_equations(exact):
    """The Kane-derived planar model satisfies the paper's eqs (34)-(35) (phi_ddot typo fixed)."""
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = rng.uniform(-3, 3, size=4)
        M = rng.uniform(-6, 6)
        xd = exact.ode(x, M)
        r = np.asarray(paper_residuals(exact.params, ca.DM(x), M, xd, small_angle=False)).ravel()
        assert np.max(np.abs(r)) < 1e-10 * (1 + abs(M) + np.max(np.abs(np.asarray(xd))))


# 5. mirror symmetry -------------------------------------------------------------------------


def test_mirror_symmetry_in_tau2(full):
    pm = list(P_SINES)
    pm[4], pm[7] = -pm[4], -pm[7]  # tau2 -> -tau2 (amplitude and offset)
    a = simulate_cvodes(full, SINES, P_SINES, 20.0, rest3d(), **TIGHT)
    b = simulate_cvodes(full, SINES, pm, 20.0, rest3d(), **TIGHT)
    assert np.max(np.abs(a.x[1])) > 1.0  # the path is really curved [m]
    assert np.max(np.abs(a.x[0] - b.x[0])) < 1e-8  # x unchanged [m]
    assert np.max(np.abs(a.x[1] + b.x[1])) < 1e-8  # y -> -y [m]


# 6. RK4 converges at fourth order ------------------------------------------------------------


def test_rk4_fourth_order(full):
    """Fig. 4 run (2, 2 N m for 20 s): end-position error against CVODES as the step halves."""
    T, p, x0 = 20.0, [2.0, 2.0], rest3d()
    ref = simulate_cvodes(full, CONST2, p, T, x0, rtol=1e-12, atol=1e-14).x[:2, -1]
    Ns = np.array([250, 500, 1000, 2000])
    errs = np.array(
        [np.linalg.norm(RK4Rollout(full, CONST2, int(N), compiled=False)(x0, p, T).x[:2, -1] - ref) for N in Ns]
    )
    pairwise = np.log2(errs[:-1] / errs[1:])
    slope = np.polyfit(np.log(T / Ns), np.log(errs), 1)[0]
    assert 3.5 <= slope <= 4.5, (slope, pairwise)  # least-squares order over the four steps
    assert 3.5 <= pairwise[-1] <= 4.5, pairwise  # the most asymptotic pair
    assert errs[-1] < 1e-4  # and it is accurate at N = 2000 [m]


# 7. batching ----------------------------------------------------------------------------------


@pytest.mark.parametrize("compiled", [False, True])
def test_batch_equals_single(full, compiled, tmp_path, monkeypatch):
    monkeypatch.setenv("SPHERE_OPT_CACHE", str(tmp_path))  # a compile of our own, not a cache hit
    rk = RK4Rollout(full, SINES, 200, compiled=compiled)
    rng = np.random.default_rng(2)
    B = 5
    P = np.array(P_SINES)[:, None] + 0.3 * rng.normal(size=(len(P_SINES), B))
    X0 = np.tile(rest3d()[:, None], (1, B))
    X0[10] = rng.normal(size=B)  # different initial spins wz
    Tv = np.linspace(5.0, 9.0, B)
    X, U = rk.batch(X0, P, Tv)
    assert X.shape == (B, 13, 201) and U.shape == (B, 2, 201)
    for b in range(B):
        one = rk(X0[:, b], P[:, b], Tv[b])
        assert np.array_equal(X[b], one.x), b  # bit for bit: the same function runs each column
        assert np.array_equal(U[b], one.u), b
    assert not np.array_equal(X[0], X[1])  # the columns really differ


# 8. the Euler-angle singularity is harmless ------------------------------------------------


def test_singularity_crossing_60s(full):
    """2, 2 N m for 60 s passes within ~0.5 deg of theta = 90 deg (near t = 16.4 s), where the
    Euler rates blow up; the quaternion state does not notice."""
    h = 0.005  # a fine output grid resolves the close pass
    tr = simulate_cvodes(full, CONST2, [2.0, 2.0], 60.0, rest3d(), dt_out=h, **TIGHT)
    r = tr.report
    assert np.max(np.abs(r["theta"])) > 1.5  # within 4 deg of the XYZ singularity [rad]
    w = np.sqrt(r["wx"] ** 2 + r["wy"] ** 2 + r["wz"] ** 2)
    assert np.max(np.abs(np.diff(r["psi"]))) / h > 10 * np.max(w)  # Euler rates >> |omega|
    assert tr.finite
    assert np.max(np.abs(r["quat_norm"] - 1.0)) < 1e-6
    assert rel_energy_residual(tr) <= 1e-6


# kinematics ----------------------------------------------------------------------------------


def test_rolling_constraint_and_euler_rates(full):
    """Finite differences of (x, y) equal the reported centre velocity and Rs (wy, -wx), and the
    paper's Euler-rate form (eqs 30-31) of the rolling constraint holds away from theta = +-90 deg."""
    h = 0.005
    tr = simulate_cvodes(full, SINES, P_SINES, 8.0, rest3d(), dt_out=h, **TIGHT)
    r, Rs = tr.report, full.params.Rs
    fd = lambda s: (s[2:] - s[:-2]) / (2 * h)  # noqa: E731  central difference, O(h^2)
    mid = slice(1, -1)
    xd, yd = fd(r["x"]), fd(r["y"])
    assert np.max(np.hypot(xd, yd)) > 0.5  # it moves [m/s]
    assert np.max(np.abs(xd - r["vx"][mid])) < 1e-4 and np.max(np.abs(yd - r["vy"][mid])) < 1e-4
    assert np.max(np.abs(xd - Rs * r["wy"][mid])) < 1e-4 and np.max(np.abs(yd + Rs * r["wx"][mid])) < 1e-4
    # eqs (30)-(31) in Euler rates; phi and psi are unwrapped by Trajectory.report
    ph, th = r["phi"][mid], r["theta"][mid]
    phd, thd, psd = fd(r["phi"]), fd(r["theta"]), fd(r["psi"])
    ok = np.abs(np.cos(th)) > 0.3
    assert ok.sum() > 0.5 * ok.size
    ex = Rs * (thd * np.cos(ph) - psd * np.sin(ph) * np.cos(th))
    ey = -Rs * (phd + psd * np.sin(th))
    assert np.max(np.abs((ex - xd)[ok])) < 1e-3 and np.max(np.abs((ey - yd)[ok])) < 1e-3


def test_newton_euler_balances(full):
    """Independent of Kane: at random states, the full model's accelerations satisfy
    (a) angular momentum about the contact point C: dH_C/dt + v_C x P = (r_P - r_C) x m_p g,
    (b) the pendulum's momentum about O along motor 2's axis = tau2, and
    (c) the same along motor 1's axis = tau1 (link 1 is massless, both axes pass through O).
    Relative tolerance 1e-9."""
    p = full.params
    x, u = ca.SX.sym("x", 13), ca.SX.sym("u", 2)
    w, qx, qy, qz = x[2], x[3], x[4], x[5]
    n = w * w + qx * qx + qy * qy + qz * qz
    R = (
        ca.vertcat(  # own quaternion -> matrix (w, x, y, z), body to world
            ca.horzcat(w * w + qx * qx - qy * qy - qz * qz, 2 * (qx * qy - w * qz), 2 * (qx * qz + w * qy)),
            ca.horzcat(2 * (qx * qy + w * qz), w * w - qx * qx + qy * qy - qz * qz, 2 * (qy * qz - w * qx)),
            ca.horzcat(2 * (qx * qz - w * qy), 2 * (qy * qz + w * qx), w * w - qx * qx - qy * qy + qz * qz),
        )
        / n
    )
    lam, xi, om = x[6], x[7], x[8:11]
    Ry = ca.vertcat(
        ca.horzcat(ca.cos(lam), 0, ca.sin(lam)), ca.horzcat(0, 1, 0), ca.horzcat(-ca.sin(lam), 0, ca.cos(lam))
    )
    Rx = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, ca.cos(xi), -ca.sin(xi)), ca.horzcat(0, ca.sin(xi), ca.cos(xi)))
    Rl = R @ Ry
    a1, a2 = R[:, 1], Rl[:, 0]
    om_p = om + a1 * x[11] + a2 * x[12]
    r_OP = Rl @ Rx @ ca.DM([0, 0, -p.l])
    r_CO = ca.DM([0, 0, p.Rs])
    v_O = ca.cross(om, r_CO)
    v_P = v_O + ca.cross(om_p, r_OP)
    g = ca.DM([0, 0, -p.Mp * p.g])
    xd = full.ode(x, u)
    ddt = lambda e: ca.jtimes(e, x, xd)  # noqa: E731  time derivative along the model's motion
    H_C = p.Is * om + p.Ms * ca.cross(r_CO, v_O) + p.Mp * ca.cross(r_CO + r_OP, v_P)
    bal_C = ddt(H_C) + ca.cross(v_O, p.Mp * v_P) - ca.cross(r_CO + r_OP, g)
    h_O = p.Mp * ca.cross(r_OP, v_P)
    tq_O = ddt(h_O) + ca.cross(v_O, p.Mp * v_P) - ca.cross(r_OP, g)  # torque from the joints
    F = ca.Function("ne", [x, u], [bal_C, ca.dot(a2, tq_O) - u[1], ca.dot(a1, tq_O) - u[0], xd])
    rng = np.random.default_rng(3)
    for _ in range(20):
        xv = full.normalize_state(
            np.concatenate([rng.normal(size=2), rng.normal(size=4), rng.uniform(-np.pi, np.pi, 2), rng.normal(size=5)])
        )
        uv = rng.uniform(-6, 6, 2)
        c, e2, e1, xdv = (np.asarray(v).ravel() for v in F(xv, uv))
        scale = 1 + np.max(np.abs(xdv)) + np.max(np.abs(uv))
        assert np.max(np.abs(c)) < 1e-9 * scale * p.Mp * p.g  # [N m]
        assert abs(e2[0]) < 1e-9 * scale * p.Mp * p.g and abs(e1[0]) < 1e-9 * scale * p.Mp * p.g


# --- the octant: three quarter-circumference rolls turn the shell by pi/2 about z (issue 32) ---


def roll_legs(model, legs, x0, T_leg=1.0):
    """The model's kinematics (its ode's first 8 rows, xdot = Rs wy, ydot = -Rs wx and the
    quaternion rate) integrated along rest-to-rest straight rolls without spin (a quintic
    distance in each leg), to 1e-12: the final (x, y, quaternion)."""
    Rs = model.params.Rs
    q = np.asarray(x0[:8], dtype=float)
    for leg in legs:
        d = np.array([np.cos(leg.beta), np.sin(leg.beta)])

        def rhs(t, qq, leg=leg, d=d):
            s = t / T_leg
            v = leg.s * (30 * s**2 - 60 * s**3 + 30 * s**4) / T_leg  # speed of the quintic rest-to-rest
            u = np.array([-v * d[1] / Rs, v * d[0] / Rs, 0.0, 0.0, 0.0])  # omega = z x v / Rs, no spin
            return np.asarray(model.ode(np.concatenate([qq, u]), np.zeros(2))).ravel()[:8]

        q = solve_ivp(rhs, (0.0, T_leg), q, method="DOP853", rtol=1e-13, atol=1e-14).y[:, -1]
    return q[:2], q[2:6]


def test_octant_turns_the_shell_by_a_quarter_turn_about_z():
    """Forward, sideways, back by a quarter circumference each: the contact point closes an octant
    (area pi Rs^2 / 2) and the shell turns by pi / 2 about the vertical, to 1e-6 rad; the
    target of problems/octant.yaml is that geometry's."""
    problem, _ = load_problem(Path(__file__).resolve().parents[1] / "problems" / "octant.yaml")
    m = problem.model
    a = np.pi * m.params.Rs / 2
    legs = [Leg(0.0, a), Leg(np.pi / 2, a), Leg(np.pi, a)]
    pos, q = roll_legs(m, legs, problem.x0)
    assert np.hypot(pos[0] - problem.terminal["x"], pos[1] - problem.terminal["y"]) < 1e-9  # [m]
    assert attitude.geodesic_angle(problem.terminal_attitude, q) < 1e-6  # [rad]
    R = quat_matrix_np(q)
    assert np.allclose(R @ [0, 0, 1], [0, 0, 1], atol=1e-9)  # a turn about the vertical only
    assert np.isclose(np.arctan2(R[1, 0], R[0, 0]), -np.pi / 2, atol=1e-6)
    _, qs = compose(legs, m.params.Rs, problem.x0[2:6])  # the closed form of models.geodesic agrees
    assert attitude.geodesic_angle(qs[-1], q) < 1e-9


def test_a_single_roll_does_not_turn_about_z():
    """The counter-case: one leg forward, the same length, is a pure pitch (the test above fails
    for a model that spins while it rolls)."""
    m = full_3d()
    x0 = m.state_from({})
    _, q = roll_legs(m, [Leg(0.0, np.pi * m.params.Rs / 2)], x0)
    assert attitude.geodesic_angle(attitude.from_axis_angle([0, 1, 0], np.pi / 2), q) < 1e-6

"""The paper's polynomial baseline (section 7, Figs 6-7): a quintic X(t), inverted for the torque.

1. Fit the quintic X(t) to X, Xdot, Xddot at t = 0 and t = T (the paper's conditions (39)-(40)).
2. Invert the small-angle model (eqs 37-38) for the pendulum angle alpha(t) and torque M(t).
   Subtracting (38) from (37) leaves the pendulum's internal dynamics along the prescribed X(t):

       Mp l (Rs - l) alpha_ddot = c alpha_dot^2 alpha + Mp g l alpha + (J - c) phi_ddot,

   with c = Mp Rs l and J = (Mp + Ms) Rs^2 + Is. Since l < Rs the left coefficient is positive
   (0.24 kg m^2 for Table 1), so alpha has an unstable mode of sqrt(Mp g l / (Mp l (Rs - l))) = 9.9 rad/s: the system is
   non-minimum-phase and integrating this equation forward from rest diverges
   (``inversion: forward`` shows it). The paper's inversion must therefore have been
   quasi-static (``inversion: quasi_static``, the default): drop alpha_ddot and the
   alpha_dot^2 term, so alpha = -(J - c) phi_ddot / (Mp g l), then M = -J phi_ddot from (37)
   (identical to (38) under the same approximation).
3. Replay the torque open loop through CVODES on the problem's model, and also on the exact
   planar model and on the full model (tau2 = 0, tau1 = -M), and report the velocity actually
   reached against the desired one (the paper's Fig. 7).
"""

from __future__ import annotations

import time
from typing import Annotated, Literal

import numpy as np
from pydantic import ConfigDict, Field

from ..core.errors import one_line
from ..core.problem import Problem
from ..core.result import Result
from ..core.stats import Stats, Status
from ..core.torques import Constant, ControlLaw, Samples
from ..core.trajectory import Trajectory
from ..dynamics.simulate import simulate_cvodes
from ..models import full_3d, planar_exact
from ..models.planar import quasi_static_lean, quasi_static_torque, shell_angle
from ..models.rolling import rolling_inertia
from .registry import Cost, SolverOptions, values_per_sample

WARM_START = False  # a closed-form construction: nothing to warm-start


def applies(problem: Problem) -> bool:
    """Straight-line problems: a model that rolls along a line, with terminal x and v."""
    return problem.law is None and _straight(problem)


def _straight(problem: Problem) -> bool:
    return problem.model.ground == ("x",) and {"x", "v"} <= set(problem.terminal)


class Options(SolverOptions):
    """The polynomial baseline's options, the problem file's ``polynomial:`` section; each is
    described in its field."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    inversion: Literal["quasi_static", "forward"] = Field(
        "quasi_static",
        description="quasi_static (the paper's, stable) or forward (integrates the unstable "
        "internal dynamics: a demonstration)",
    )
    n_samples: Annotated[int, Field(ge=10, strict=True)] = Field(701, description="torque samples over [0, T] [-]")
    rtol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-9, description="CVODES relative tolerance of the replays [-]")
    output_dt: Annotated[float, Field(gt=0)] = Field(0.02, description="replay output step [s]")


def costs(problem: Problem, options: Options) -> list[Cost]:
    """The inverted torque's samples."""
    per = values_per_sample(problem.model)
    return [Cost(f"{options.n_samples} torque samples", values=options.n_samples * per)]


def quintic(T: float, start: tuple[float, float, float], end: tuple[float, float, float]) -> np.ndarray:
    """Coefficients c0..c5 of X(t) = sum c_k t^k meeting (X, Xdot, Xddot) at 0 and T."""
    rows = []
    for t in (0.0, T):
        rows.append([t**k for k in range(6)])
        rows.append([k * t ** (k - 1) if k >= 1 else 0.0 for k in range(6)])
        rows.append([k * (k - 1) * t ** (k - 2) if k >= 2 else 0.0 for k in range(6)])
    A = np.array(rows)
    b = np.array([start[0], start[1], start[2], end[0], end[1], end[2]])
    return np.linalg.solve(A, b)


def _poly_eval(c: np.ndarray, t: np.ndarray, der: int = 0) -> np.ndarray:
    p = np.polynomial.polynomial
    return p.polyval(t, p.polyder(c, der) if der else c)


def invert(problem: Problem, T: float, n: int, inversion: str) -> dict[str, np.ndarray]:
    """Inverse dynamics along the quintic; returns arrays t, X, V, A, alpha, alpha_dot, M."""
    p = problem.model.params
    term = problem.terminal_conditions()
    x0 = problem.model.evaluate_report(problem.x0[:, None], np.zeros((problem.model.nu, 1)))
    start = (float(x0["x"][0]), float(x0["v"][0]), 0.0)
    end = (term["x"], term["v"], term.get("a_shell", 0.0))
    c = quintic(T, start, end)
    t = np.linspace(0.0, T, n)
    X, V, A = (_poly_eval(c, t, k) for k in range(3))
    phdd = shell_angle(p, A)
    if inversion == "quasi_static":
        al = quasi_static_lean(p, phdd)
        ald = np.gradient(al, t, edge_order=2)
        M = quasi_static_torque(p, phdd)
    else:  # forward integration of the unstable internal dynamics (RK4 on the grid)
        J, cc = rolling_inertia(p), p.Mp * p.Rs * p.l
        d = p.Mp * p.l * (p.Rs - p.l)  # > 0: the internal dynamics are unstable
        al, ald = np.zeros(n), np.zeros(n)

        def rhs(k_t, y):
            a_dd = (cc * y[1] ** 2 * y[0] + p.Mp * p.g * p.l * y[0] + (J - cc) * np.interp(k_t, t, phdd)) / d
            return np.array([y[1], a_dd])

        y = np.zeros(2)
        for k in range(n - 1):
            h = t[k + 1] - t[k]
            k1 = rhs(t[k], y)
            k2 = rhs(t[k] + h / 2, y + h / 2 * k1)
            k3 = rhs(t[k] + h / 2, y + h / 2 * k2)
            k4 = rhs(t[k] + h, y + h * k3)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            if not np.all(np.isfinite(y)) or abs(y[0]) > 1e6:
                al[k + 1 :], ald[k + 1 :] = np.inf, np.inf
                break
            al[k + 1], ald[k + 1] = y
        with np.errstate(invalid="ignore"):
            aldd = np.gradient(ald, t)
            M = -(J * phdd - cc * aldd + cc * ald**2 * al)
    return {"t": t, "X": X, "V": V, "A": A, "alpha": al, "alpha_dot": ald, "M": M, "coefficients": c}


def solve(problem: Problem, options: Options, guess=None, progress: bool = False) -> Result:
    """The quintic-plus-inversion baseline on a straight-line problem."""
    model = problem.model
    if not _straight(problem):
        raise ValueError(
            f"the polynomial baseline needs a straight-line problem (planar model, terminal x and v); "
            f"{problem.name!r} is not one"
        )
    T = problem.horizon.T
    t0 = time.perf_counter()
    inv = invert(problem, T, options.n_samples, options.inversion)
    t = inv["t"]
    x = model.state_from({"x": inv["X"], "v": inv["V"], "alpha": inv["alpha"], "alpha_dot": inv["alpha_dot"]})
    u = inv["M"][None, :]
    P = np.sum(np.asarray(model.power.map(t.size)(x, u)), axis=0)
    with np.errstate(invalid="ignore"):
        work = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(t))])
    planned = Trajectory(model, t, x, u, work)
    finite = bool(np.all(np.isfinite(x)) and np.all(np.isfinite(u)))
    stats = {"inversion": options.inversion, "T": T}
    extra: dict = {"quintic_coefficients": inv["coefficients"].tolist()}
    replay, status, msg = None, "ok", f"quintic X(t) inverted {options.inversion.replace('_', '-')}ly over T = {T:g} s"
    lo, hi = problem.bounds.tau
    peak = float(np.max(np.abs(inv["M"]))) if finite else float("inf")
    if not finite:
        status = "diverged"
        msg = "forward inversion diverged: the pendulum's internal dynamics are unstable along a prescribed X(t)"
    elif not (lo - 1e-9 <= np.min(inv["M"]) and np.max(inv["M"]) <= hi + 1e-9):
        status = "infeasible"  # a replay of such a torque only ends in CVODES giving up
        msg = (
            f"infeasible: the torque that the quintic X(t) needs peaks at |M| = {peak:.4g} N m, outside the "
            f"torque bound [{lo:g}, {hi:g}] N m; not replayed"
        )
    else:
        try:
            law = ControlLaw((Samples(t, "linear"),))
            replay = simulate_cvodes(model, law, inv["M"], T, problem.x0, options.output_dt, options.rtol, 1e-11)
            extra["replays"] = _cross_replays(problem, t, inv, T, options)
        except RuntimeError as exc:
            status, msg = "replay_failed", f"{msg}, but the replay failed: {one_line(exc)}"
    stats["wall_time_s"] = time.perf_counter() - t0
    stats["peak_torque"] = peak
    return Result(
        problem=problem,
        solver="polynomial",
        message=msg,
        status=Status.SUCCESS if status == "ok" else Status(status),
        trajectory=planned,
        replay=replay,
        stats=Stats.from_dict(stats),
        settings=options.model_dump(),
        extra=extra,
    )


def _cross_replays(problem: Problem, t: np.ndarray, inv: dict, T: float, options: Options) -> dict:
    """Open-loop replays of M(t) on the exact planar and the full model (Fig. 7)."""
    out = {}
    p = problem.model.params
    desired_v = inv["V"][-1]
    samples = Samples(t, "linear")
    for name, model, law, law_params in (
        ("planar_exact", planar_exact(p), ControlLaw((samples,)), inv["M"]),
        ("full_3d", full_3d(p), ControlLaw((samples, Constant())), np.concatenate([-inv["M"], [0.0]])),
    ):
        x0 = model.state_from({})  # at rest at the origin
        tr = simulate_cvodes(model, law, law_params, T, x0, options.output_dt, options.rtol, 1e-11)
        rep, mt = tr.report, tr.measured  # the maxima on the measured (dense) samples, the curves on the output grid
        v_des = np.interp(tr.t, t, inv["V"])
        gap = np.abs(mt.report["v"] - np.interp(mt.t, t, inv["V"]))
        out[name] = {
            "final_x": float(rep["x"][-1]),
            "final_v": float(rep["v"][-1]),
            "desired_v": float(desired_v),
            "max_velocity_gap": float(np.max(gap)),
            "peak_power1": float(np.max(np.abs(mt.report[model.motors[0].power]))),
            "t": tr.t[::10].tolist(),
            "v": rep["v"][::10].tolist(),
            "v_desired": v_des[::10].tolist(),
        }
    return out

"""The triangle baseline of a reconfiguration (Bai, Svinin and Yamamoto 2018): rest-to-rest straight
rolls along geodesics composed into a spherical-triangle maneuver, each leg planned on its own.

1. Three geodesic legs that reach the terminal position and attitude (``models.geodesic``: the
   shortest of those found from seeded starts); the horizon shared by them in proportion to
   sqrt(length).
2. Each leg planned by the straight-line planner: collocation, least effort, rest to rest, along
   its straight line (within ``line_tolerance``), ending at the leg's position and attitude; the
   next leg starts from that end.
3. The legs' torques joined and replayed open loop through CVODES over the whole horizon.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Annotated

import numpy as np
from pydantic import Field

from ..core.paths import Polyline
from ..core.problem import Horizon, Objective, PathSpec, Problem
from ..core.result import Result, trajectory_metrics
from ..core.stats import Stats, Status
from ..core.torques import ControlLaw, Samples
from ..core.trajectory import Trajectory
from ..dynamics.simulate import simulate_cvodes
from ..models.geodesic import compose, leg_durations, legs_positions, plan_legs
from ..models.rolling import rolling_states
from .registry import SolverOptions

WARM_START = False  # a construction from the legs: nothing to warm-start
# at rest at T: every rate zero, the pendulum down, the motors idle (not steady_arrival, whose
# pendulum rates repeat the zero rates: redundant equality rows)
REST = {k: 0.0 for k in ("wx", "wy", "wz", "lam_dot", "xi_dot", "pend_dx", "pend_dy", "tau1", "tau2")}


def applies(problem: Problem) -> bool:
    """A rest-to-rest reconfiguration: a terminal attitude and terminal x, y, fixed horizon."""
    t = problem.terminal
    return problem.terminal_attitude is not None and "x" in t and "y" in t and not problem.horizon.free


class Options(SolverOptions):
    starts: Annotated[int, Field(ge=1)] = Field(24, description="seeded starts of the legs' geometry")
    seed: int = Field(0, description="seed of those starts")
    line_tolerance: Annotated[float, Field(gt=0)] = Field(
        0.01, description="largest distance of a leg from its straight line [m]"
    )
    intervals: Annotated[int, Field(ge=10)] = Field(60, description="collocation intervals per leg")
    rtol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-9, description="CVODES relative tolerance of the replay")
    output_dt: Annotated[float, Field(gt=0)] = Field(0.02, description="replay output step [s]")
    replay_tol: Annotated[float, Field(gt=0)] = Field(
        1e-3, description="largest boundary error of the joined replay [m, rad, ...] for a success"
    )


def _leg_guess(model, x_start: np.ndarray, leg, T: float) -> Trajectory:
    """A leg's guess: rolled rest to rest along its line without spin (a quintic distance), the
    pendulum hanging (offset to the start's joint angles), zero torques."""
    t = np.linspace(0.0, T, max(601, int(T / 0.005) + 1))
    pos = legs_positions(x_start[:2], [leg], np.array([T]), t)
    X = rolling_states(model, t, pos, x_start[model.quat_slice], spin=False)
    X[6:8] += (x_start[6:8] - X[6:8, 0])[:, None]
    return Trajectory(model, t, model.normalize_state(X), np.zeros((model.nu, t.size)), np.zeros(t.size))


def solve(problem: Problem, options: Options, guess=None, progress: bool = False) -> Result:
    """The three-leg geodesic maneuver, each leg by collocation (module docstring)."""
    from . import collocation

    if not applies(problem):
        raise ValueError(f"the triangle baseline needs a rest-to-rest reconfiguration; {problem.name!r} is not one")
    t0 = time.perf_counter()
    m, x0 = problem.model, np.asarray(problem.x0, dtype=float)
    Rs = m.params.Rs
    p0 = x0[:2]
    dp = np.array([problem.terminal["x"], problem.terminal["y"]]) - p0
    q0 = x0[m.quat_slice]
    legs = plan_legs(dp, q0, problem.terminal_attitude, Rs, 3, options.starts, options.seed)
    durations = leg_durations(legs, problem.horizon.T)
    _, attitudes = compose(legs, Rs, q0)
    ts, xs, us, results, laws = [], [], [], [], []
    start, t_off, p = x0, 0.0, p0.copy()
    ok = True
    for i, (leg, T_i, q_i) in enumerate(zip(legs, durations, attitudes)):
        p_next = p + leg.s * np.array([np.cos(leg.beta), np.sin(leg.beta)])
        sub = Problem(
            name=f"{problem.name}_leg{i + 1}",
            model=m,
            x0=start,
            horizon=Horizon(float(T_i)),
            initial={"tau1": 0.0, "tau2": 0.0},
            terminal={"x": float(p_next[0]), "y": float(p_next[1]), **REST},
            bounds=problem.bounds,
            path=PathSpec(Polyline((tuple(p), tuple(p_next))), "radial", options.line_tolerance, 0.0, False),
            objective=Objective(effort=1.0),
            terminal_attitude=q_i,
        )
        opts = collocation.Options(scheme="radau", degree=3, intervals=options.intervals)
        r = collocation.solve(sub, opts, guess=_leg_guess(m, start, leg, float(T_i)), progress=progress)
        results.append(r)
        ok = ok and r.status is Status.SUCCESS
        tr = r.trajectory
        keep = slice(0, None) if i == 0 else slice(1, None)
        ts.append(tr.t[keep] + t_off)
        xs.append(tr.x[:, keep])
        us.append(tr.u[:, keep])
        law = r.extra["control_law"]  # the leg's torque samples, as its replay applied them
        first = 0 if i == 0 or law["hold"] == "previous" else 1  # a linear law's shared sample once
        laws.append((np.asarray(law["times"])[first:] + t_off, np.asarray(law["values"])[:, first:], law["hold"]))
        start, t_off, p = m.normalize_state(tr.x[:, -1]), t_off + float(tr.t[-1]), p_next
    t, x, u = np.concatenate(ts), np.hstack(xs), np.hstack(us)
    P = np.sum(np.asarray(m.power.map(t.size)(x, u)), axis=0)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(t))])
    planned = Trajectory(m, t, x, u, work)
    times, values, hold = np.concatenate([a for a, _, _ in laws]), np.hstack([b for _, b, _ in laws]), laws[0][2]
    law = ControlLaw(tuple(Samples(times, hold) for _ in range(m.nu)))
    replay = simulate_cvodes(m, law, values.ravel(), float(t[-1]), x0, options.output_dt, options.rtol, 1e-11)
    leg_info = [
        {
            "beta": leg.beta,
            "length": leg.s,
            "duration": float(T_i),
            "status": str(r.status.value),
            "effort": float((r.replay_metrics or r.metrics).get("effort", np.nan)),
        }
        for leg, T_i, r in zip(legs, durations, results)
    ]
    be = float(trajectory_metrics(problem, replay)["boundary_error"])
    status = Status.SUCCESS if ok else Status.FAILED
    msg = f"three geodesic legs ({', '.join(f'{leg.s:.3g} m' for leg in legs)}), each by collocation"
    if not ok:
        msg += f"; a leg failed: {next(r.message for r in results if r.status is not Status.SUCCESS)}"
    elif be > options.replay_tol:
        status = Status.REPLAY_DISAGREES
        msg += f"; the joined open-loop replay misses the end by {be:.3g} (boundary error)"
    return Result(
        problem=dataclasses.replace(problem),
        solver="triangle",
        message=msg,
        status=status,
        trajectory=planned,
        replay=replay,
        control_params=values.ravel(),
        stats=Stats.from_dict({"wall_time_s": time.perf_counter() - t0}),
        settings=options.model_dump(),
        extra={
            "legs": leg_info,
            "control_law": {"type": "samples", "hold": hold, "times": times.tolist(), "values": values.tolist()},
        },
    )

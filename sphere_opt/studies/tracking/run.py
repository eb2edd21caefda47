"""The closed loop: a plan, a controller and a plant, period by period; its metrics.

Each period k: the plant's state is measured (with Gaussian noise of standard deviation
``noise`` on every error coordinate, :mod:`.errors`: metres, radians and rad/s alike), the
controller returns du, the plant advances one period under sat(tau_ff + du) and a push if one
acts then. The controller's wall time per step is measured; a step longer than the period is a
deadline miss (the loop waits for it: simulated time does not run on).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .controllers import make_controller
from .errors import NE, local, retract_np
from .plan import Plan
from .plants import make_plant
from .tvlqr import reference_at

PUSH_DURATION = 0.1  # [s] a push's force acts this long from its start time


@dataclass(frozen=True)
class Push:
    """A horizontal force (fx, fy) [N] on the shell's centre over [t, t + PUSH_DURATION)."""

    t: float
    fx: float
    fy: float

    def force(self, t0: float, dt: float) -> np.ndarray:
        """The force over the period [t0, t0 + dt): the push's mean over it (its overlap)."""
        overlap = max(0.0, min(t0 + dt, self.t + PUSH_DURATION) - max(t0, self.t))
        return np.array([self.fx, self.fy]) * overlap / dt


@dataclass
class TrackRun:
    """One closed-loop run: t (n,), the plant's states X (13, n), the controller's du (2, n - 1),
    its step wall and CPU times [s] (n - 1,) (the machine's load inflates the wall time, less the
    CPU time), the slip speed [m/s] at each period's end (n - 1,)."""

    controller: str
    plant: str
    t: np.ndarray
    X: np.ndarray
    du: np.ndarray
    step_times: np.ndarray
    step_cpu_times: np.ndarray
    slip: np.ndarray
    info: dict = field(default_factory=dict)


def closed_loop(
    plan: Plan,
    controller: str,
    plant: str,
    mismatch: dict[str, float] | None = None,
    noise: float = 0.0,
    push: Push | None = None,
    seed: int = 0,
    dt: float = 0.02,
    nmpc_options: dict | None = None,
) -> TrackRun:
    """Run ``controller`` on ``plant`` along ``plan`` (module docstring); ``dt`` the control period [s]."""
    if controller == "nmpc":  # NMPC runs at its own period, one NLP interval
        from .nmpc import NMPCOptions

        dt = NMPCOptions(**(nmpc_options or {})).period
    ctrl = make_controller(controller, plan, dt, nmpc_options)
    pl = make_plant(plant, plan, dt, dict(mismatch or {}))
    rng = np.random.default_rng(seed)
    N = int(round(plan.T / dt))
    t = np.arange(N + 1) * dt
    X = np.empty((13, N + 1))
    X[:, 0] = plan.X[:, 0]
    pl.reset(X[:, 0])
    du = np.zeros((2, N))
    times, cpu = np.zeros(N), np.zeros(N)
    for k in range(N):
        x = X[:, k]
        if noise > 0:
            x = retract_np(x, local(x, x) + rng.normal(0.0, noise, NE))
        t0, c0 = time.perf_counter(), time.process_time()
        du[:, k] = ctrl.step(k, x)
        times[k], cpu[k] = time.perf_counter() - t0, time.process_time() - c0
        force = push.force(t[k], dt) if push is not None else np.zeros(2)
        X[:, k + 1] = pl.advance(t[k], du[:, k], force)
    info = dict(getattr(ctrl, "info", {}))
    return TrackRun(controller, plant, t, X, du, times, cpu, np.asarray(pl.slip), info)


def applied_torque(plan: Plan, run: TrackRun, h: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """(times (m,), torque (2, m)) [N m] the plant applied, on a grid of step ``h`` [s]:
    sat(tau_ff + du)."""
    dt = float(run.t[1] - run.t[0])
    n = int(round(dt / h))
    tf = (np.arange(run.du.shape[1] * n) + 0.5) * (dt / n)
    lo, hi = plan.tau_bounds
    return tf, np.clip(plan.tau_at(tf) + np.repeat(run.du, n, axis=1), lo, hi)


def path_errors(plan: Plan, t: np.ndarray, X: np.ndarray) -> np.ndarray:
    """The path error [m] (n,) of the ground track: to the problem's path as the problem
    measures it (radial or to the reference point); without a path, to the plan's own position
    at the same time."""
    spec = plan.path
    x, y = X[0], X[1]
    if spec is None:
        r = reference_at(plan, t)
        return np.hypot(x - r[0], y - r[1])
    if spec.error == "reference":
        xr, yr = spec.path.reference(t, t[-1:])
        return np.hypot(x - xr, y - yr)
    return np.asarray(spec.path.distance(x, y), dtype=float)


def run_metrics(plan: Plan, run: TrackRun) -> dict:
    """The metrics of a run (units in the names' docs, docs/how-to/track.md)."""
    t, X = run.t, run.X
    err = path_errors(plan, t, X)
    rms = float(np.sqrt(np.trapezoid(err**2, t) / t[-1]))
    r = reference_at(plan, t)
    track = np.hypot(X[0] - r[0], X[1] - r[1])
    tf, tau = applied_torque(plan, run)
    lo, hi = plan.tau_bounds
    sat = np.any((tau <= lo + 1e-9) | (tau >= hi - 1e-9), axis=0)
    dt = float(t[1] - t[0])
    st = run.step_times
    v_end = plan.params.Rs * np.array([X[9, -1], -X[8, -1]])
    v_ref = plan.params.Rs * np.array([r[9, -1], -r[8, -1]])
    return {
        "max_path_error": float(err.max()),
        "rms_path_error": rms,
        "max_tracking_error": float(track.max()),
        "terminal_position_error": float(track[-1]),
        "terminal_speed_error": float(np.linalg.norm(v_end - v_ref)),
        "terminal_path_error": float(err[-1]),
        "peak_tau1": float(np.max(np.abs(tau[0]))),
        "peak_tau2": float(np.max(np.abs(tau[1]))),
        "time_saturated": float(np.count_nonzero(sat) * (tf[1] - tf[0]) if tf.size > 1 else 0.0),
        "step_time_median": float(np.median(st)),
        "step_time_p99": float(np.percentile(st, 99)),
        "step_time_max": float(st.max()),
        "step_cpu_time_median": float(np.median(run.step_cpu_times)),
        "step_cpu_time_p99": float(np.percentile(run.step_cpu_times, 99)),
        "deadline": dt,
        "deadline_misses": int(np.count_nonzero(st > dt)),
        "slip_max": float(run.slip.max()) if run.slip.size else 0.0,
    }

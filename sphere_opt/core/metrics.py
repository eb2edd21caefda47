"""Metrics of a motion against a problem: the numbers every solver reports.

All functions take a report dict (arrays of shape (n,), or (B, n) for a batch of B motions on a
common time grid ``t`` of shape (n,), or (B, n)) so that the GA can score a whole population at
once and collocation and replays use the very same definitions.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np

from . import attitude, objectives
from .constraints import contact_weight, friction_violation, problem_constraints  # noqa: F401 (the metrics API)
from .motion import Motion
from .paths import Circle
from .problem import Problem

if TYPE_CHECKING:
    from ..models.base import Model

Report: TypeAlias = Mapping[str, np.ndarray]  # report quantity -> samples (n,) or (B, n)
Getter: TypeAlias = Callable[[str], Any]  # compute_metrics' memoised lookup of a table entry


def path_errors(problem: Problem, rep: Report, t: np.ndarray) -> np.ndarray | None:
    """Path error at every sample [m], shape like rep['x'], or None without a path."""
    return Motion(problem, rep, t).path_error


def join_time(err: np.ndarray, t: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """(join time [s], largest error from then on [m]) of path errors ``err`` (n,) or (B, n) on
    times ``t``: the first time after which the error stays within ``tol`` to the end, the
    crossing interpolated linearly between the last sample outside and the first inside; inf
    (both) when the last sample is outside. A motion within ``tol`` throughout joins at t[0]."""
    within = err <= tol
    n = err.shape[-1]
    tt = np.broadcast_to(t, err.shape)
    outside = ~within
    last_out = np.where(outside.any(axis=-1), n - 1 - np.argmax(outside[..., ::-1], axis=-1), -1)
    joined = within[..., -1]
    k = np.clip(last_out, 0, n - 2)[..., None]  # the crossing lies in [t_k, t_k+1]
    e0, e1 = np.take_along_axis(err, k, -1)[..., 0], np.take_along_axis(err, k + 1, -1)[..., 0]
    t0, t1 = np.take_along_axis(tt, k, -1)[..., 0], np.take_along_axis(tt, k + 1, -1)[..., 0]
    frac = np.clip(np.divide(e0 - tol, e0 - e1, out=np.ones_like(e0), where=e0 != e1), 0.0, 1.0)
    t_join = np.where(last_out < 0, tt[..., 0], t0 + frac * (t1 - t0))
    after = np.arange(n) > last_out[..., None]
    worst_after = np.max(np.where(after, err, 0.0), axis=-1)
    return np.where(joined, t_join, np.inf), np.where(joined, worst_after, np.inf)


def constraint_violations(
    problem: Problem, rep: Report, t: np.ndarray, motion: Motion | None = None
) -> dict[str, np.ndarray]:
    """Named constraint violations, each >= 0 (0 when satisfied), in the constraint's own units:
    one per constraint of :func:`sphere_opt.core.constraints.problem_constraints`, under its name
    (``bc:<name>@0`` / ``bc:<name>@T``, ``tau``, ``tau_rate``, ``angle:<name>``, ``power``,
    ``power_sum``, ``friction`` (a fraction of the robot's weight), ``path_tolerance``, ``sweep``
    (rad)). ``motion``: the :class:`Motion` of (rep, t), if one is at hand (its results are shared)."""
    return (motion or Motion(problem, rep, t)).violations


CONTACT_METRICS = ("normal_force_min", "normal_force_max", "tangential_force_max", "friction_required")


def contact_metrics(rep: Report) -> dict[str, np.ndarray]:
    """normal_force_min, normal_force_max, tangential_force_max [N] and friction_required,
    mu_req = max over t of |F_t| / N (inf when N <= 0 at some sample: no mu will do)."""
    N = rep["contact_N"]
    F = np.hypot(rep["contact_Fx"], rep["contact_Fy"])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(N > 0, F / N, np.inf)
    return dict(zip(CONTACT_METRICS, (N.min(axis=-1), N.max(axis=-1), F.max(axis=-1), ratio.max(axis=-1))))


def peak_power_names(model: Model) -> tuple[str, ...]:
    """The metric names of the motors' peak powers, ``peak_<power>`` per motor of ``model`` in
    its order (``peak_power1``, ``peak_power2`` on the full model)."""
    return tuple(f"peak_{m.power}" for m in model.motors)


def compute_metrics(
    problem: Problem, rep: Report, t: np.ndarray, motion: Motion | None = None, names: Iterable[str] | None = None
) -> dict[str, np.ndarray]:
    """All metrics of a motion (or a batch of them) against ``problem``.

    Returns float arrays of shape () (or (B,)), except ``final_position`` (2,) (or (B, 2)) and
    ``final_attitude`` (4,) (or (B, 4)): final_time, final_position, distance, with x and y
    terminal conditions position_error [m], with a terminal attitude final_attitude (the unit
    quaternion (w, x, y, z) at T) and attitude_error (the geodesic angle to it) [rad],
    peak_<power> of each motor (peak_power1, ...), peak_power_sum, every objective term's value
    (``sphere_opt.core.objectives``: peak_power, effort, energy, and with a path path_error),
    boundary_error, constraint_violation, worst_constraint, objective, and with a path
    max_path_error, max_path_error_pct, rms_path_error, swept_angle, join_time and
    max_path_error_after_join (:func:`join_time`, with the path tolerance, 0.05 m without one);
    with the contact force in ``rep`` (``contact_N``, ...), :func:`contact_metrics`.
    ``motion``: the :class:`Motion` of (rep, t), if one is at hand (its results are shared).
    ``names``: compute only these metrics (those of them the problem has), and only what they
    read, e.g. the GA's objectives during its search; None: all. Each value is the same either way.
    """
    mo = motion or Motion(problem, rep, t)
    table = _metric_table(problem, rep, t, mo)
    memo: dict[str, np.ndarray | None] = {}

    def get(k: str) -> Any:
        if k not in memo:
            memo[k] = table[k](get)
        return memo[k]

    want = table if names is None else set(names)
    m: dict[str, np.ndarray] = {}
    for k in table:  # the table's order, whichever names are asked for
        if k in want and not k.startswith("_") and (v := get(k)) is not None:
            m[k] = v
    return m


def _metric_table(problem: Problem, rep: Report, t: np.ndarray, mo: Motion) -> dict[str, Callable[[Getter], Any]]:
    """Metric name -> function of ``get`` (the memoised lookup of another entry) computing it, in
    the order :func:`compute_metrics` reports them; entries named ``_...`` are shared parts, not
    metrics; a function may return None (no such metric)."""
    x, y = rep["x"], rep["y"]
    spec = problem.path
    f: dict[str, Callable[[Getter], Any]] = {
        "final_time": lambda get: np.asarray(t[..., -1], dtype=float),
        "final_position": lambda get: np.stack([x[..., -1], y[..., -1]], axis=-1),
        "distance": lambda get: np.sum(np.hypot(np.diff(x, axis=-1), np.diff(y, axis=-1)), axis=-1),
        **{
            name: (lambda get, k=m.power: mo.motor_peaks[0][k])
            for name, m in zip(peak_power_names(problem.model), problem.model.motors)
        },
        "peak_power_sum": lambda get: mo.motor_peaks[1],
    }
    goal = problem.terminal
    if "x" in goal and "y" in goal:  # the distance from the terminal position [m]
        f["position_error"] = lambda get: np.hypot(x[..., -1] - goal["x"], y[..., -1] - goal["y"])
    if problem.terminal_attitude is not None:  # the geodesic angle from the terminal attitude [rad]
        q_T = np.asarray(problem.terminal_attitude, dtype=float)
        f["final_attitude"] = lambda get: np.stack([rep[n][..., -1] for n in attitude.QUAT_NAMES], axis=-1)
        f["attitude_error"] = lambda get: attitude.geodesic_angle(q_T, np.moveaxis(get("final_attitude"), -1, 0))
    if spec is not None:
        tol = spec.tolerance if spec.tolerance is not None else 0.05

        def err() -> np.ndarray:
            e = mo.path_error
            assert e is not None  # the problem has a path
            return e

        f["max_path_error"] = lambda get: err().max(axis=-1)
        f["max_path_error_pct"] = lambda get: 100 * get("max_path_error") / spec.path.scale
        f["rms_path_error"] = lambda get: mo.rms_path_error
        f["swept_angle"] = lambda get: mo.swept_angle
        f["_joined"] = lambda get: join_time(err(), t, tol)
        f["join_time"] = lambda get: get("_joined")[0]
        f["max_path_error_after_join"] = lambda get: get("_joined")[1]

    def term_metric(term: objectives.ObjectiveTerm) -> Callable[[Getter], Any]:
        return lambda get: term.metric(mo, problem.objective)

    def contact_metric(k: str) -> Callable[[Getter], Any]:
        return lambda get: get("_contact")[k]

    for term in objectives.TERMS:
        if spec is not None or not term.needs_path:
            f[term.name] = term_metric(term)
    if "contact_N" in rep:
        f["_contact"] = lambda get: contact_metrics(rep)
        for k in CONTACT_METRICS:
            f[k] = contact_metric(k)

    def boundary_error(get: Getter) -> np.ndarray:
        bcs = [mo.violations[c.name] for c in mo.constraints if c.kind == "boundary"]
        out: np.ndarray = np.max(bcs, axis=0) if bcs else np.zeros_like(get("final_time"))
        return out

    def worst_constraint(get: Getter) -> np.ndarray | None:
        if not mo.violations:
            return None
        names = np.array(list(mo.violations) + ["none"])
        stacked = get("_stacked")
        return names[np.where(stacked.max(axis=0) > 0, np.argmax(stacked, axis=0), len(mo.violations))]

    f["_stacked"] = lambda get: np.stack(list(mo.violations.values()), axis=0)
    f["boundary_error"] = boundary_error
    f["constraint_violation"] = lambda get: (
        get("_stacked").max(axis=0) if mo.violations else np.zeros_like(get("final_time"))
    )
    f["worst_constraint"] = worst_constraint
    f["objective"] = lambda get: objective_value(
        problem, {k: get(k) for k in ("final_time", *problem.objective.terms())}
    )
    return f


def objective_value(problem: Problem, m: Mapping[str, Any]) -> np.ndarray:
    """The weighted objective from metrics ``m`` (as computed by :func:`compute_metrics`)."""
    total = np.zeros_like(np.asarray(m["final_time"], dtype=float))
    for term, w in problem.objective.terms().items():
        total = total + w * np.asarray(m[term], dtype=float)
    return total


def steady_accelerations(problem: Problem, n_dirs: int = 144) -> np.ndarray:
    """Steady accelerations (n_dirs, 2) [m/s^2] of the full model's centre at the edge of what
    the problem's torque bounds allow: the pendulum held still at a tilt (lam, xi) (all rates
    zero, so the shell's spin does not enter), the torques that keep lam_ddot = xi_ddot = 0 (the
    ode is affine in them), and the centre's acceleration Rs (wy_dot, -wx_dot) they give; along
    each of ``n_dirs`` rays of the (lam, xi) plane the tilt is bisected out to where a torque
    reaches its bound (or to 1.5 rad)."""
    m = problem.model
    names = ("lam", "xi", "wx", "wy", "lam_dot", "xi_dot")
    if not set(names) <= set(m.state_names):
        raise ValueError(
            f"steady accelerations are computed for the full 3-D model (states {', '.join(names)}), not {m.name}"
        )
    ix = {k: m.state_names.index(k) for k in names}
    lo, hi = problem.bounds.tau
    beta = np.linspace(0.0, 2 * np.pi, n_dirs, endpoint=False)
    ode = m.ode.map(n_dirs)

    def at(tilt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        X = np.tile(np.asarray(problem.x0, dtype=float)[:, None], (1, n_dirs))
        X[ix["lam"]], X[ix["xi"]] = tilt * np.cos(beta), tilt * np.sin(beta)
        f0, f1, f2 = (
            np.asarray(ode(X, np.tile(np.array(u, dtype=float)[:, None], (1, n_dirs))))
            for u in ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0))
        )
        f1, f2 = f1 - f0, f2 - f0
        a, b, c, d = f1[ix["lam_dot"]], f2[ix["lam_dot"]], f1[ix["xi_dot"]], f2[ix["xi_dot"]]
        r1, r2 = -f0[ix["lam_dot"]], -f0[ix["xi_dot"]]
        det = a * d - b * c  # the ode is affine in tau: solve the 2 x 2 system ray by ray
        tau = np.array([(d * r1 - b * r2) / det, (a * r2 - c * r1) / det])
        f = f0 + tau[0] * f1 + tau[1] * f2
        ok = np.all((tau >= lo) & (tau <= hi), axis=0)
        return ok, m.params.Rs * np.stack([f[ix["wy"]], -f[ix["wx"]]], axis=-1)

    good, bad = np.zeros(n_dirs), np.full(n_dirs, 1.5)
    ok_far, _ = at(bad)
    good[ok_far] = bad[ok_far]
    for _ in range(30):
        mid = 0.5 * (good + bad)
        ok, _ = at(mid)
        good, bad = np.where(ok & ~ok_far, mid, good), np.where(~ok & ~ok_far, mid, bad)
    return at(good)[1]


def timed_lag_floor(problem: Problem) -> dict[str, float]:
    """A floor under the largest distance to a timed reference point on a circle, for a robot
    starting at rest where the reference starts. Along the unit vector e(t) from the start to
    the reference point, the robot has come at most a_e t^2 / 2, a_e the largest steady
    acceleration along e (:func:`steady_accelerations`), while the reference is a chord
    2 r sin(w t / 2) away; the distance is at least the largest difference of the two. (The
    steady limit bounds the motion only as far as the pendulum's swing adds nothing to it; from
    rest the pendulum must first swing up, so the true floor is higher.) Returns
    {accel_limit (the largest steady acceleration) [m/s^2], reference_speed [m/s], lag [m],
    lag_pct [% of the radius], at_time [s]}."""
    spec = problem.path
    if spec is None or spec.error != "reference" or not isinstance(spec.path, Circle):
        raise ValueError("timed_lag_floor needs a circle with a timed reference point")
    acc = steady_accelerations(problem)
    r, T = spec.path.radius, problem.horizon.T
    w = 2 * np.pi * spec.path.laps / T
    t = np.linspace(1e-6, T / 2, 20001)
    xr, yr = spec.path.reference(t, T)
    d = np.stack([xr - problem.x0[0], yr - problem.x0[1]])
    chord = np.hypot(*d)
    a_e = np.max(acc @ (d / chord), axis=0)
    gap = chord - 0.5 * np.maximum(a_e, 0.0) * t**2
    k = int(np.argmax(gap))
    return {
        "accel_limit": float(np.max(np.hypot(*acc.T))),
        "reference_speed": w * r,
        "lag": float(gap[k]),
        "lag_pct": float(100 * gap[k] / r),
        "at_time": float(t[k]),
    }

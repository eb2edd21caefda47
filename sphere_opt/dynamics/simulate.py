"""Forward simulation: CVODES (accurate, adaptive) and fixed-step RK4 (fast, compiled, batched).

Both take a model, a :class:`~sphere_opt.core.torques.ControlLaw`, its parameter vector ``p`` and a
horizon ``T`` [s], and return a :class:`Trajectory` sampled on a uniform output grid. A CVODES
trajectory also keeps the motion measured densely (``Trajectory.dense``, :func:`measuring_grid`),
on which its metrics are computed: a peak between output samples is then not missed.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Any

import casadi as ca
import numpy as np

from ..core.torques import ControlLaw
from ..core.trajectory import Trajectory
from ..models.base import Model
from .compile import NativeFunction, compile_to_library


def _grid(T: float, dt: float) -> np.ndarray:
    n = max(1, int(round(T / dt)))
    return np.linspace(0.0, T, n + 1)


# The step [s] of the grid a CVODES motion is measured on (with the torque law's breakpoints and
# the output grid): 1 ms, at which a smooth peak is within ~P'' h^2 / 8 of the sampled one, far
# below 0.1 % on these motions (their powers vary on 0.1 s scales); the kinks of a torque law are
# measured exactly, at its breakpoints.
MEASURE_DT = 1e-3


def measuring_grid(T: float, dt_out: float, breakpoints: np.ndarray, step: float = MEASURE_DT) -> np.ndarray:
    """The times [s] a motion over [0, T] is measured on: the output grid (step ``dt_out``), a
    uniform grid of step at most ``step`` (and at most ``dt_out``) and the ``breakpoints`` within
    [0, T], sorted, once each (times within 1e-12 T of an earlier one dropped, the output grid's
    kept)."""
    out = _grid(T, dt_out)
    b = np.asarray(breakpoints, dtype=float).ravel()
    extra = np.concatenate([_grid(T, min(step, dt_out)), b[(b > 0) & (b < T)]])
    tol = 1e-12 * max(T, 1.0)
    j = np.searchsorted(out, extra)
    below, above = out[np.clip(j - 1, 0, out.size - 1)], out[np.clip(j, 0, out.size - 1)]
    gap = np.minimum(np.abs(extra - below), np.abs(extra - above))
    t = np.unique(np.concatenate([out, extra[gap > tol]]))
    keep = np.concatenate([[True], np.diff(t) > tol])
    return t[keep]


def _ode_with_law(model: Model, law: ControlLaw):
    x = ca.SX.sym("x", model.nx)
    t, T = ca.SX.sym("t"), ca.SX.sym("T")
    p = ca.SX.sym("p", law.n_params)
    u = law.expr(t, p, T)
    return x, t, p, T, u, model.ode(x, u), ca.sum1(model.power(x, u))


# CVODES's linear multistep methods: BDF (orders 1-5, Newton iterations with the ODE's Jacobian:
# for stiff motions) and Adams-Moulton (orders 1-12, functional (fixed-point) iterations, no
# Jacobian: cheaper per step, and fewer steps on smooth non-stiff motions).
CVODES_METHODS = {
    "bdf": {"linear_multistep_method": "bdf", "nonlinear_solver_iteration": "newton"},
    "adams": {"linear_multistep_method": "adams", "nonlinear_solver_iteration": "functional"},
}


def simulate_cvodes(
    model: Model,
    law: ControlLaw,
    p,
    T: float,
    x0,
    dt_out: float = 0.02,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    max_num_steps: int = 100000,
    method: str = "bdf",
    measure_dt: float | None = MEASURE_DT,
) -> Trajectory:
    """Integrate with CVODES (variable order, adaptive step) to time T.

    One integration gives the output grid (step ``dt_out``) and, with ``measure_dt``, the
    trajectory's ``dense`` copy on :func:`measuring_grid` (which holds the output grid, the law's
    breakpoints and a step of at most ``measure_dt``): CVODES's own interpolant between its
    steps, so the two agree at the output times bit for bit.

    Args:
        p: control-law parameters (law.n_params,). x0: initial state (nx,).
        dt_out: output sampling step [s]; rtol, atol: CVODES tolerances.
        method: ``bdf`` or ``adams`` (``CVODES_METHODS``): both meet rtol/atol; Adams is the
            cheaper on non-stiff motions.
        measure_dt: the dense copy's largest step [s]; None: no dense copy (the metrics are
            then taken on the output grid).
    Raises:
        ValueError: an unknown method.
        RuntimeError: when CVODES fails (the message names the time reached where possible).
    """
    if method not in CVODES_METHODS:
        raise ValueError(f"CVODES method must be one of {sorted(CVODES_METHODS)}, not {method!r}")
    x, t, ps, Ts, u, xdot, power = _ode_with_law(model, law)
    tout = _grid(T, dt_out)
    tgrid = tout if measure_dt is None else measuring_grid(T, dt_out, law.breakpoints(p, T), measure_dt)
    dae = {"x": x, "p": ca.vertcat(ps, Ts), "t": t, "ode": xdot, "quad": power}
    opts: dict[str, Any] = {"abstol": atol, "reltol": rtol, "max_num_steps": max_num_steps, **CVODES_METHODS[method]}
    F = ca.integrator("cvodes_sim", "cvodes", dae, 0.0, tgrid[1:], opts)
    pv = np.concatenate([np.asarray(p, dtype=float).ravel(), [T]])
    x0 = model.normalize_state(np.asarray(x0, dtype=float).ravel())
    try:
        out = F(x0=x0, p=pv)
    except RuntimeError as exc:
        raise RuntimeError(f"CVODES failed: {str(exc).splitlines()[-1]}") from None
    X = np.column_stack([x0, np.asarray(out["xf"])])
    W = np.concatenate([[0.0], np.asarray(out["qf"]).ravel()])
    U = law.evaluate(tgrid, p, T)
    if measure_dt is None:
        return Trajectory(model, tgrid, X, U, W)
    dense = Trajectory(model, tgrid, X, U, W)
    i = np.searchsorted(tgrid, tout)  # the output times are grid points (measuring_grid keeps them)
    return Trajectory(model, tout, X[:, i], U[:, i], W[i], dense=dense)


def rk4_step(f, x, t, p, T, h):
    """One classical RK4 step of ``dx/dt = f(x, t, p, T)`` from (x, t) with step ``h``: the new
    state (CasADi expressions; ``f`` a Function)."""
    k1 = f(x, t, p, T)
    k2 = f(x + h / 2 * k1, t + h / 2, p, T)
    k3 = f(x + h / 2 * k2, t + h / 2, p, T)
    k4 = f(x + h * k3, t + h, p, T)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


class RK4Rollout:
    """Fixed-step RK4 rollouts built with ``mapaccum``, optionally compiled, batchable.

    ``fn``: ``(x0[nx], p[np], T) -> (X[nx, N+1], U[nu, N+1], W[1, N+1])`` (W is motor work) with N steps
    of T/N, so T may differ per call (minimum-time problems). :meth:`batch` evaluates many (x0, p, T) columns in
    one call: compiled rollouts run as native code through ctypes on ``n_threads`` threads
    (no DM conversion); in the virtual machine through ``Function.map(B, "thread", n)``.

    Args:
        n_steps: number of RK4 steps N over [0, T].
        compiled: compile to native code with the system C compiler (falls back to the VM).
        n_threads: threads for batched calls.
    """

    def __init__(self, model: Model, law: ControlLaw, n_steps: int, compiled: bool = True, n_threads: int = 2):
        self.model, self.law, self.n_steps, self.n_threads = model, law, n_steps, n_threads
        x, t, p, T, u, xdot, power = _ode_with_law(model, law)
        xa = ca.SX.sym("xa", model.nx + 1)  # the state, then the motor work
        f = ca.Function("f", [xa, t, p, T], [ca.substitute(ca.vertcat(xdot, power), x, xa[:-1])])
        # One step as a function of (x, t) and of c(p, T), the parts that depend on the law's
        # parameters and the horizon alone (the spline's coefficients, the step h): those are
        # computed once per rollout rather than in every step (CasADi's extract_parametric), and
        # common subexpressions are merged (k2 and k3 evaluate the law at the same time, and the
        # inlined ODE copies share terms). The same arithmetic as a plain step. The step also
        # outputs the torque at its start time (k1's), which gives the torque grid.
        xnext, u_t = ca.cse([rk4_step(f, xa, t, p, T, T / n_steps), u])
        (xnext, u_t), c_syms, c_exprs = ca.extract_parametric([xnext, u_t], ca.vertcat(p, T), {"extract_trivial": True})
        c = ca.vertcat(ca.SX.sym("c_unused"), *c_syms)  # never empty
        coeffs = ca.Function("rk4_coefficients", [p, T], [ca.vertcat(0, *c_exprs)], ["p", "T"], ["c"])
        step = ca.Function("rk4_step", [xa, t, c], [xnext, u_t], ["x", "t", "c"], ["xnext", "u"])
        acc = step.mapaccum("rk4_acc", n_steps)
        x0 = ca.MX.sym("x0", model.nx)
        pm, Tm = ca.MX.sym("p", law.n_params), ca.MX.sym("T")
        tk = ca.DM(np.linspace(0, 1, n_steps + 1)).T * Tm
        Xs, Us = acc(ca.vertcat(x0, 0), tk[:, :-1], ca.repmat(coeffs(pm, Tm), 1, n_steps))
        X = ca.horzcat(ca.vertcat(x0, 0), Xs)
        U = ca.horzcat(Us, law.function()(tk[:, -1], pm, Tm))
        fn = ca.Function(
            f"rollout_{model.name}_{law.n_params}_{n_steps}",
            [x0, pm, Tm],
            [X[:-1, :], U, X[-1, :]],
            ["x0", "p", "T"],
            ["X", "U", "W"],
        )
        self.fn = fn
        self.native: NativeFunction | None = None
        if compiled:
            so = compile_to_library(fn)
            if so is not None:
                self.fn = ca.external(fn.name(), str(so))
                self.native = NativeFunction(so, fn)
        self._batched: dict[int, ca.Function] = {}
        self._pool = ThreadPoolExecutor(max_workers=n_threads) if self.native is not None and n_threads > 1 else None

    def _native_run(self, X0: np.ndarray, P: np.ndarray, Tv: np.ndarray, b: slice, X, U, W) -> None:
        native = self.native
        assert native is not None  # called only when the compiled library loaded
        for j in range(b.start, b.stop):
            native([X0[j], P[j], Tv[j]], [X[j], U[j], W[j]])

    def _run(self, X0: np.ndarray, P: np.ndarray, Tv: np.ndarray):
        """Rollouts for row-stacked inputs X0 (B, nx), P (B, np), Tv (B, 1) -> X (B, nx, N+1),
        U (B, nu, N+1), W (B, N+1)."""
        B, n = X0.shape[0], self.n_steps + 1
        if self.native is None:
            if B not in self._batched:
                self._batched[B] = self.fn.map(B, "thread", self.n_threads)
            X, U, W = self._batched[B](X0.T, P.T, Tv.T)
            X = np.asarray(X).reshape(self.model.nx, B, n).transpose(1, 0, 2)
            U = np.asarray(U).reshape(self.model.nu, B, n).transpose(1, 0, 2)
            return X, U, np.asarray(W).reshape(B, n)
        # column-major (nx, N+1) per rollout is row-major (N+1, nx): write straight into it
        X = np.empty((B, n, self.model.nx))
        U = np.empty((B, n, self.model.nu))
        W = np.empty((B, n))
        X0, P, Tv = (np.ascontiguousarray(a, dtype=float) for a in (X0, P, Tv))
        if self._pool is None or B == 1:
            self._native_run(X0, P, Tv, slice(0, B), X, U, W)
        else:
            edges = np.linspace(0, B, min(self.n_threads, B) + 1).astype(int)
            futs = [
                self._pool.submit(self._native_run, X0, P, Tv, slice(a, b), X, U, W)
                for a, b in zip(edges[:-1], edges[1:])
            ]
            for f in futs:
                f.result()
        return X.transpose(0, 2, 1), U.transpose(0, 2, 1), W

    def __call__(self, x0, p, T: float) -> Trajectory:
        """One rollout as a :class:`Trajectory`."""
        x0 = self.model.normalize_state(np.asarray(x0, dtype=float))
        X, U, W = self._run(x0[None, :], np.asarray(p, dtype=float).reshape(1, -1), np.array([[float(T)]]))
        return Trajectory(self.model, np.linspace(0, T, self.n_steps + 1), X[0], U[0], W[0])

    def batch(self, x0, P, T) -> tuple[np.ndarray, np.ndarray]:
        """Many rollouts in one call.

        Args:
            x0: (nx,) shared or (nx, B). P: parameters (np, B). T: scalar or (B,).
        Returns:
            X of shape (B, nx, N+1) and U of shape (B, nu, N+1).
        """
        P = np.atleast_2d(np.asarray(P, dtype=float))
        B = P.shape[1]
        x0 = self.model.normalize_state(np.asarray(x0, dtype=float))
        X0 = np.tile(x0[:, None], (1, B)) if x0.ndim == 1 else x0
        Tv = np.broadcast_to(np.asarray(T, dtype=float), (B,))[:, None]
        X, U, _ = self._run(X0.T, P.T, Tv)
        return X, U

"""Nonlinear MPC over the full model: a receding horizon (default 2 s) of multiple shooting in the
minimal error coordinates about the plan (:mod:`.errors`), the plan's torque fed forward and the
NLP's controls its corrections du, solved by IPOPT on compiled derivatives (the project's fastest
NLP path for the full model, :func:`sphere_opt.nlp.shooting.compiled_dependencies`).

Each interval is one control period of the closed loop (``period`` [s], default 0.1 s, one RK4
step by default, :mod:`.discrete`); the stage cost is TVLQR's (:mod:`.tvlqr`'s Bryson weights, ten times
at the horizon's end). Past the plan's end the horizon shrinks: the nodes after T weigh
nothing and the node at T takes the terminal weight (the NLP's shape stays fixed).
Warm start: the plan itself (zero error, zero correction) at the first step, then the previous
solution shifted by one interval, with its multipliers. ``rti``: one IPOPT iteration per step
from that warm start, a real-time-iteration-like scheme (IPOPT is an interior-point method, so
it is not the SQP real-time iteration exactly).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import casadi as ca
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ...models.base import Model
from .discrete import period_map, stage_times
from .errors import NE, local, retract
from .plan import Plan
from .tvlqr import ERROR_SCALES, TERMINAL_FACTOR, TORQUE_SCALE, reference_at

NMPC_FLAGS = ("-O2",)  # a small NLP called thousands of times: its C is worth optimising


class NMPCOptions(BaseModel):
    """NMPC settings. horizon [s]; period [s] (one NLP interval, one control period); rti: one
    IPOPT iteration per step; max_iter: IPOPT's iterations per step otherwise; compiled: C code
    of the NLP's derivatives (CasADi's virtual machine without)."""

    model_config = ConfigDict(extra="forbid")
    horizon: float = Field(2.0, gt=0)
    period: float = Field(0.1, gt=0)
    rti: bool = False
    max_iter: int = Field(10, ge=1)
    compiled: bool = True
    substeps: int = Field(1, ge=1)
    hessian: Literal["gauss_newton", "exact"] = "gauss_newton"


def _nlp(model: Model, n: int, dt: float, substeps: int) -> tuple[dict, int]:
    """The NLP over n intervals: variables [E (12, n + 1), DU (2, n)], parameters [e0, Xr (13,
    n + 1), U_ff (2, (2 substeps + 1) n), node weights (n + 1,), the nominal misses (12, n)],
    g: E_0 - e0 and the n shooting gaps."""
    Phi = period_map(model, dt, substeps)
    e, e1, du = ca.SX.sym("e", NE), ca.SX.sym("e1", NE), ca.SX.sym("du", model.nu)
    xr, xr1 = ca.SX.sym("xr", model.nx), ca.SX.sym("xr1", model.nx)
    uff = ca.SX.sym("uff", model.nu, 2 * substeps + 1)
    # the gap less the nominal map's own miss of the plan (its RK4 error over the interval, a
    # parameter, :func:`nominal_miss`): the plan followed exactly is then a solution
    b = ca.SX.sym("b", NE)
    gap = ca.Function("gap", [e, du, e1, xr, xr1, uff, b], [local(xr1, Phi(retract(xr, e), du, uff)) - b - e1])
    E, DU = ca.MX.sym("E", NE, n + 1), ca.MX.sym("DU", model.nu, n)
    e0, Xr = ca.MX.sym("e0", NE), ca.MX.sym("Xr", model.nx, n + 1)
    Uff = ca.MX.sym("Uff", model.nu, (2 * substeps + 1) * n)
    Bias = ca.MX.sym("Bias", NE, n)
    gaps = gap.map(n)(E[:, :-1], DU, E[:, 1:], Xr[:, :-1], Xr[:, 1:], Uff, Bias)
    Wk = ca.MX.sym("Wk", 1, n + 1)  # each node's weight: 1, TERMINAL_FACTOR at the horizon's end or T, 0 past T
    w = ca.DM(1.0 / ERROR_SCALES**2)
    f = ca.sum2(Wk * ca.sum1((E**2) * w)) + ca.sumsqr(DU) / TORQUE_SCALE**2
    x = ca.vertcat(ca.vec(E), ca.vec(DU))
    p = ca.vertcat(e0, ca.vec(Xr), ca.vec(Uff), Wk.T, ca.vec(Bias))
    g = ca.vertcat(E[:, 0] - e0, ca.vec(gaps))
    return {"x": x, "p": p, "f": f, "g": g}, x.numel()


def nominal_miss(model: Model, dt: float, substeps: int) -> ca.Function:
    """``(xr, xr1, U_ff) -> b`` (12,): the error at the next reference state of the period map
    from the reference state under the feedforward alone."""
    Phi = period_map(model, dt, substeps)
    xr, xr1 = ca.SX.sym("xr", model.nx), ca.SX.sym("xr1", model.nx)
    uff = ca.SX.sym("uff", model.nu, 2 * substeps + 1)
    return ca.Function("nominal_miss", [xr, xr1, uff], [local(xr1, Phi(xr, ca.DM.zeros(model.nu), uff))])


def gauss_newton_hessian(nlp: dict) -> ca.Function:
    """The Hessian of the Lagrangian without the constraints' curvature: the objective's own,
    constant (it is quadratic). IPOPT then needs first derivatives of the dynamics only."""
    x, p = nlp["x"], nlp["p"]
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nlp["g"].numel())
    H = ca.triu(lam_f * ca.hessian(nlp["f"], x)[0])
    return ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [H], ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])


@dataclass
class NMPC:
    """The NMPC controller (module docstring); ``step(k, x)`` -> du (2,) [N m] for the closed
    loop's period k (the closed loop runs at this controller's ``period``)."""

    plan: Plan
    options: NMPCOptions
    dt: float
    n: int
    solver: ca.Function
    name: str = "nmpc"
    info: dict = field(default_factory=dict)
    _Xr: np.ndarray = field(default_factory=lambda: np.zeros((13, 0)))
    _U: np.ndarray = field(default_factory=lambda: np.zeros((2, 0)))
    _ff: np.ndarray = field(default_factory=lambda: np.zeros((2, 0)))
    _B: np.ndarray = field(default_factory=lambda: np.zeros((12, 0)))
    _w: np.ndarray | None = None
    _lam_x: np.ndarray | None = None
    _lam_g: np.ndarray | None = None

    @classmethod
    def build(cls, model: Model, plan: Plan, dt: float, options: NMPCOptions) -> NMPC:
        from ...nlp.shooting import compiled_dependencies

        n = max(1, int(round(options.horizon / dt)))
        nlp, _ = _nlp(model, n, dt, options.substeps)
        ipopt = {
            "print_level": 0,
            "max_iter": 1 if options.rti else options.max_iter,
            "tol": 1e-6,
            "acceptable_tol": 1e-4,
            "warm_start_init_point": "yes",
            "warm_start_bound_push": 1e-6,
            "warm_start_mult_bound_push": 1e-6,
            "mu_init": 1e-4,
            "sb": "yes",
        }
        opts: dict[str, Any] = {"ipopt": ipopt, "print_time": False, "error_on_fail": False}
        if options.hessian == "gauss_newton":
            opts["hess_lag"] = gauss_newton_hessian(nlp)
        solver = ca.nlpsol("nmpc", "ipopt", nlp, opts)
        compiled = False
        if options.compiled:
            so = compiled_dependencies(solver, NMPC_FLAGS)
            if so is not None:
                solver = ca.nlpsol("nmpc", "ipopt", str(so), opts)
                compiled = True
        c = cls(plan, options, dt, n, solver)
        # the reference, feedforward and nominal misses on the whole grid, sliced at each step
        K = int(round(plan.T / dt)) + n + 1
        t = np.minimum(np.arange(K + 1) * dt, plan.T)
        c._Xr = reference_at(plan, t)
        m = 2 * options.substeps + 1
        c._U = plan.tau_at(np.minimum(np.concatenate([stage_times(ti, dt, options.substeps) for ti in t[:-1]]), plan.T))
        c._ff = plan.tau_at(t)
        miss = nominal_miss(model, dt, options.substeps).map(K)
        c._B = np.asarray(miss(c._Xr[:, :-1], c._Xr[:, 1:], c._U.reshape(2, K * m)))
        c.info = {"horizon": n * dt, "intervals": n, "period": dt, "rti": options.rti, "compiled": compiled}
        return c

    def _parameters(self, k: int, e0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        dt, n = self.dt, self.n
        t_all = (k + np.arange(n + 1)) * dt
        last = int(np.searchsorted(t_all, self.plan.T + 1e-9) - 1)  # the last node at or before T
        wk = np.where(t_all <= self.plan.T + 1e-9, 1.0, 0.0)
        wk[last] = TERMINAL_FACTOR
        m = 2 * self.options.substeps + 1
        U = self._U[:, k * m : (k + n) * m]
        lo, hi = self.plan.tau_bounds
        ff = self._ff[:, k : k + n]
        Xr, B = self._Xr[:, k : k + n + 1], self._B[:, k : k + n]
        p = np.concatenate([e0, Xr.ravel(order="F"), U.ravel(order="F"), wk, B.ravel(order="F")])
        nE = NE * (n + 1)
        lbx = np.concatenate([np.full(nE, -np.inf), (lo - ff).ravel(order="F")])
        ubx = np.concatenate([np.full(nE, np.inf), (hi - ff).ravel(order="F")])
        return p, lbx, ubx

    def step(self, k: int, x: np.ndarray) -> np.ndarray:
        n = self.n
        e0 = local(self._Xr[:, k], x)
        p, lbx, ubx = self._parameters(k, e0)
        nE = NE * (n + 1)
        if self._w is None:
            w0 = np.zeros(nE + 2 * n)
            w0[:NE] = e0
            args: dict[str, Any] = {"x0": w0}
        else:  # the previous solution one interval on; the last interval repeated
            E = self._w[:nE].reshape(NE, n + 1, order="F")
            DU = self._w[nE:].reshape(2, n, order="F")
            w0 = np.concatenate(
                [np.hstack([E[:, 1:], E[:, -1:]]).ravel(order="F"), np.hstack([DU[:, 1:], DU[:, -1:]]).ravel(order="F")]
            )
            w0[:NE] = e0
            args = {"x0": w0, "lam_x0": self._lam_x, "lam_g0": self._lam_g}
        sol = self.solver(p=p, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0, **args)
        self._w = np.asarray(sol["x"]).ravel()
        self._lam_x, self._lam_g = np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel()
        du = self._w[nE : nE + 2]
        return np.clip(du, lbx[nE : nE + 2], ubx[nE : nE + 2])

"""The shooting NLP: the GA's torque parameters as decision variables, the motion by integration.

Decision vector ``w = [z; S; e]``:

* ``z`` (n_var,): the genes of a :class:`~sphere_opt.core.encoding.Encoding` (the GA's own
  family: the same profile, knot count, pinned torques, gene bounds and, with a free horizon,
  T as the last gene). Three-piece knot times are always in the ``fractions`` coordinates
  (smooth, within box bounds); the ``sorted`` genes of the paper-faithful files span the same
  set of splines, so the family is the same.
* ``S`` (nx, M - 1): the states at the starts of segments 2..M (multiple shooting; empty for
  single shooting, M = 1), tied to the end of the previous segment by continuity equalities.
* ``e``: epigraph variables, one per ``peak`` objective term (``peak_power``, and
  ``path_error`` with ``path_measure: max``): the peak becomes ``e`` with the term's
  ``peak_rows`` at every grid point.

The motion is integrated in normalised time s = t / T in [0, 1] (so that T may be a decision)
on N steps: RK4 through ``mapaccum`` (``integrator: rk4``; exact AD derivatives of the discrete
map) or CVODES with forward sensitivities between the grid points (``integrator: cvodes``).
The constraints are the problem's constraint objects (:mod:`sphere_opt.core.constraints`) on
the N + 1 grid points: continuity, then boundary conditions (equalities, or within +-eq_tol),
torque and slew bounds, the ``path`` constraints' row blocks (``parts``, bounds from
``nlp_bounds``) in the order of their ``rank``, the swept angle, then the epigraph rows of the
peak terms. The objective is each term's NLP form (:mod:`sphere_opt.core.objectives`): ``time``
T, ``peak`` its epigraph variable, ``integral`` and ``rms`` the trapezoid rule of the integrand
on the grid (``rms``: the root of its mean); an ``abs_integral`` term, and the friction cone
(whose rows need the contact force per point), are refused with a one-line error.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..core import objectives
from ..core.constraints import (
    AttitudeCondition,
    BoundaryCondition,
    BoundsContext,
    FrictionCone,
    SlewBound,
    Sweep,
    TorqueBound,
    by_name,
    effective_angles,
    path_constraints,
    problem_constraints,
)
from ..core.encoding import Encoding
from ..core.objectives import PointQuantities
from ..core.problem import Problem
from ..dynamics.compile import compile_generated, compile_to_library
from ..dynamics.simulate import rk4_step
from .point_functions import point_function, report_function, signed_error, sweep_function

if TYPE_CHECKING:
    from .least_squares import PenalisedLeastSquares


@dataclass(frozen=True)
class NLPSettings:
    """integrator: ``rk4`` or ``cvodes``; dt: grid step [s] (N = M ceil(round(T_ref / dt) / M));
    segments: M; rtol, atol: CVODES tolerances inside the NLP; xi_guard: |xi| <= xi_guard [rad]
    on the full model (None: off); compiled: the NLP's functions and derivatives (RK4 only) as
    native code (:func:`compiled_dependencies`); eq_tol: boundary conditions within +-eq_tol
    (in their units; 0: equalities), sweep_tol [rad] likewise for the swept angle (the GA's
    feasibility uses 0.01 and 0.05: with them, the ceiling is over the GA's feasible set)."""

    integrator: str = "rk4"
    dt: float = 0.02
    segments: int = 1
    rtol: float = 1e-8
    atol: float = 1e-10
    xi_guard: float | None = 1.3
    compiled: bool = True
    eq_tol: float = 0.0
    sweep_tol: float = 0.0


def compiled_dependencies(solver: ca.Function, flags: tuple[str, ...] = ("-O1",)) -> Path | None:
    """The NLP functions an IPOPT ``nlpsol`` calls (objective, constraints, gradient, Jacobian),
    generated as C and compiled to a shared object cached by the hash of the source (so a
    second build of the same NLP costs a load); None without a C compiler or when it fails.
    A full-model NLP's Jacobian runs ~10x faster compiled than in CasADi's virtual machine
    (0.23 s against 2.7 s at N = 1500, measured), but its C is 50-60 MB: gcc -O1 took 80 s for
    single shooting and over 12 minutes for 10 segments on a loaded machine."""

    def generate(folder: str) -> None:  # generate_dependencies writes into the current folder
        cwd = os.getcwd()
        try:
            os.chdir(folder)
            solver.generate_dependencies("shooting_nlp.c")
        finally:
            os.chdir(cwd)

    return compile_generated(generate, "shooting_nlp", flags)


def compiled_functions(fns: list[ca.Function], flags: tuple[str, ...] = ("-O1",)) -> list[ca.Function] | None:
    """The Functions ``fns`` as native code (one shared object, cached as in
    :func:`compiled_dependencies`), loaded under their own names; None when compiling fails."""
    so = compile_to_library(fns, flags, "shooting_nlp")
    return None if so is None else [ca.external(fn.name(), str(so)) for fn in fns]


def decode_sym(enc: Encoding, z):
    """The symbolic :meth:`Encoding.decode` (fractions coordinates): genes -> (p, T)."""
    s = enc.settings
    if enc.free_T:
        T = z[-1]
    else:
        assert enc.T_fixed is not None  # a fixed horizon's encoding holds it
        T = ca.MX(enc.T_fixed)
    slots: dict[int, ca.MX] = {int(idx): z[gene] for gene, idx in enumerate(enc._param_of_gene)}
    slots.update((idx, ca.MX(v)) for idx, v in enc.pins.items())  # a pin overrides a gene
    vals = [slots[i] for i in range(enc.law.n_params)]
    if s.profile == "three_piece":
        g = s.min_knot_gap
        for k in range(len(enc.motors)):
            i1, i2 = enc._value_slots(k)[0] + 1, enc._value_slots(k)[0] + 3
            t1 = g + vals[i1] * (T - 3 * g)
            vals[i1], vals[i2] = t1, t1 + g + vals[i2] * (T - 2 * g - t1)
    return ca.vertcat(*vals), T


class ShootingNLP:
    """The NLP of one problem and encoding; ``solver`` is an IPOPT ``nlpsol``; ``motion(w)``
    gives the grid states; ``lbw, ubw, lbg, ubg`` the bounds. ``n_w, n_z``: sizes. ``squares_fn``
    (or None): ``w -> (r, g)``, the objective as a norm of residuals r and the constraint rows g
    of the same rollout, for ``method: least_squares``."""

    def __init__(self, problem: Problem, enc: Encoding, s: NLPSettings, ipopt: dict):
        self.problem, self.enc, self.settings = problem, enc, s
        model, law = problem.model, enc.law
        h = problem.horizon
        T_ref = float(h.T_max if h.free else h.T)
        M = s.segments
        n_seg = int(np.ceil(max(1, round(T_ref / s.dt)) / M))
        N = M * n_seg
        self.N, self.M, self.n_seg = N, M, n_seg
        nx = model.nx
        z = ca.MX.sym("z", enc.n_var)
        S = ca.MX.sym("S", nx, M - 1)
        obj, terms = problem.objective, problem.objective.terms()
        peak = [t for t in objectives.TERMS if t.name in terms and t.form(obj) == "peak"]
        e = ca.MX.sym("e", len(peak))
        self.peak = tuple(peak)
        p, T = decode_sym(enc, z)
        self.param_fn = ca.Function("params", [z], [p, T], ["z"], ["p", "T"])
        x0 = ca.DM(model.normalize_state(problem.x0))
        segment = self._segment_map(model, law, N, n_seg)
        starts = [x0] + [S[:, j] for j in range(M - 1)]
        cols: list[ca.DM | ca.MX] = [x0]
        cont = []
        for j in range(M):
            Xj = segment(starts[j], j * n_seg / N, p, T)
            cols.append(Xj)
            if j < M - 1:
                cont.append(Xj[:, -1] - S[:, j])
        X = ca.horzcat(*cols)
        tgrid = ca.DM(np.linspace(0, 1, N + 1)).T * T
        U = law.function().map(N + 1)(tgrid, p, T)
        w = ca.vertcat(z, ca.vec(S), e)
        self.n_z, self.n_S, self.n_w = enc.n_var, nx * (M - 1), w.numel()
        self.motion = ca.Function("motion", [w], [X, U, T], ["w"], ["X", "U", "T"])
        g, lbg, ubg, names = [], [], [], []

        def add(name, expr, lo, hi):
            expr = ca.vec(expr)
            n = expr.numel()
            g.append(expr)
            lbg.append(np.broadcast_to(lo, (n,)))
            ubg.append(np.broadcast_to(hi, (n,)))
            names.extend([name] * n)

        for j, gap in enumerate(cont):
            add(f"continuity{j + 1}", gap, 0.0, 0.0)
        self._bounds_and_conditions(add, X, U, tgrid, T, w)
        angles = effective_angles(problem, s.xi_guard)
        spec, signed = problem.path, signed_error(problem.path)
        power, ang, xy, err2, errs = point_function(model, spec, tuple(angles)).map(N + 1)(
            X, U, tgrid, ca.repmat(T, 1, N + 1)
        )
        q = PointQuantities(power, U, err2, errs, signed, X, {n: ang[i, :] for i, n in enumerate(angles)})
        cons = problem_constraints(problem, angles)
        ctx = BoundsContext(problem, np.linspace(0, T_ref, N + 1), signed)
        for c in path_constraints(cons):
            if isinstance(c, FrictionCone):
                raise ValueError("the shooting NLP does not carry the friction cone; use collocation")
            for (name, rows), (lo, hi) in zip(c.parts, c.nlp_bounds(ctx)):
                _add_grid(add, name, rows(q, model), lo, hi)
        sweep = by_name(cons).get("sweep")
        if isinstance(sweep, Sweep):
            assert spec is not None  # a sweep is about a circle's centre
            ((lo, hi),) = sweep.nlp_bounds(ctx, s.sweep_tol)
            add(sweep.name, sweep_function(spec, N + 1)(xy), lo, hi)
        values = {}
        for k, t in enumerate(peak):
            rows, lo, hi = t.peak_rows(obj, q, e[k])
            _add_grid(add, f"epigraph:{t.name}", rows, lo, hi, per_row=True)
            values[t.name] = e[k]
        dt = ca.diff(tgrid, 1, 1)
        for t in objectives.TERMS:
            form = t.form(obj) if t.name in terms and t.name not in values else None
            if form == "time":
                values[t.name] = T
            elif form in ("integral", "rms"):
                a = _integrand_function(t, obj, model, spec).map(N + 1)(X, U, tgrid, ca.repmat(T, 1, N + 1))
                quad = ca.sum2(0.5 * (a[:, 1:] + a[:, :-1]) * dt)  # the trapezoid rule on the grid
                quad = quad / T if t.quadrature == "mean" else quad
                values[t.name] = ca.sqrt(quad) if form == "rms" else quad
        missing = [k for k in terms if k not in values]
        if missing:
            raise ValueError(f"the shooting NLP does not carry the objective term {missing[0]!r}; use collocation")
        f = sum(wt * values[k] for k, wt in terms.items())
        squares = self._squares(terms, err2, errs, U, dt, T)
        self.g_names = names
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        lo_e = np.zeros(len(peak))
        self.lbw = np.concatenate([enc.lower, np.full(self.n_S, -np.inf), lo_e])
        self.ubw = np.concatenate([enc.upper, np.full(self.n_S, np.inf), np.full(len(peak), np.inf)])
        gx = ca.vertcat(*g)
        self.g_fn = ca.Function("constraints", [w], [gx], ["w"], ["g"])
        # residuals and constraints from one rollout, so that their Jacobian integrates the
        # sensitivities once (two Functions of w, differentiated together, integrate them twice)
        self.squares_fn = (
            None
            if squares is None
            else ca.Function("squares_and_constraints", [w], [ca.vec(squares), gx], ["w"], ["r", "g"])
        )
        self.f_fn = ca.Function("objective", [w], [f], ["w"], ["f"])
        self._nlp, self._ipopt = {"x": w, "f": f, "g": gx}, ipopt
        self._solver: ca.Function | None = None
        self.compiled = False
        # the least-squares form (sphere_opt.nlp.least_squares), made on first use
        self.lsq: PenalisedLeastSquares | None = None

    @property
    def solver(self) -> ca.Function:
        """The IPOPT ``nlpsol``, built (and compiled, RK4 only) on first use."""
        if self._solver is None:
            self._solver = ca.nlpsol("shooting", "ipopt", self._nlp, self._ipopt)
            if self.settings.compiled and self.settings.integrator == "rk4":
                so = compiled_dependencies(self._solver)
                if so is not None:
                    self._solver = ca.nlpsol("shooting", "ipopt", str(so), self._ipopt)
                    self.compiled = True
        return self._solver

    def adopt_solver(self, other: ShootingNLP) -> bool:
        """Use ``other``'s IPOPT when this NLP differs from it in its bounds only (a back-off
        round's: the same variables, rows and settings; lbw, ubw, lbg, ubg are given at every
        call), so that its expansion or compile is not made again; whether it could."""
        same = other.g_names == self.g_names and other.n_w == self.n_w and other.settings == self.settings
        if other._solver is None or not same or other._ipopt != self._ipopt:
            return False
        self._solver, self.compiled = other._solver, other.compiled
        return True

    def _squares(self, terms, err2, errs, U, dt, T) -> ca.MX | None:
        """The residuals r with ||r|| = the objective when it is one term and a root of a
        trapezoid-rule sum of squares (``path_error`` with ``path_measure: rms``: r_k =
        wt sqrt(c_k / T) e_k; ``effort``: wt^(1/2) sqrt(c_k) tau_k, so ||r||^2 = the objective),
        c_k the trapezoid weights of the grid; None for any other objective."""
        if len(terms) != 1:
            return None
        ((name, wt),) = terms.items()
        c = ca.horzcat(0.5 * dt[:, :1], 0.5 * (dt[:, 1:] + dt[:, :-1]), 0.5 * dt[:, -1:])
        if name == "path_error" and objectives.get(name).form(self.problem.objective) == "rms":
            # unsigned: sqrt(e^2 + eps^2) - eps (eps = 1 nm), differentiable where e = 0 (the start)
            e = errs if signed_error(self.problem.path) else ca.sqrt(err2 + 1e-18) - 1e-9
            r = wt * ca.sqrt(c / T) * e
        elif name == "effort":
            r = np.sqrt(wt) * ca.repmat(ca.sqrt(c), U.shape[0], 1) * U
        else:
            return None
        return r

    def _bounds_and_conditions(self, add, X, U, tgrid, T, w) -> None:
        """Boundary conditions (those that depend on w), within +-eq_tol, and the torque and slew
        bounds: the problem's constraint objects (``sphere_opt.core.constraints``)."""
        problem = self.problem
        cons = problem_constraints(problem)
        for when, k in (("0", 0), ("T", -1)):
            conds = {c.quantity: c for c in cons if isinstance(c, BoundaryCondition) and c.at == when}
            names = tuple(n for n in problem.model.report_names if n in conds)
            if not names:
                continue
            vals = report_function(problem.model, names)(X[:, k], U[:, k])
            for i, n in enumerate(names):
                if ca.depends_on(vals[i], w):
                    ((lo, hi),) = conds[n].nlp_bounds(None, self.settings.eq_tol)
                    add(conds[n].name, vals[i], lo, hi)
        for c in cons:
            if isinstance(c, AttitudeCondition):
                assert problem.model.quat_slice is not None  # a Problem with an attitude has a quaternion
                ((lo, hi),) = c.nlp_bounds(None, self.settings.eq_tol)
                add(c.name, c.rows(X[problem.model.quat_slice, -1]), lo, hi)
        by = by_name(cons)
        tau, slew = by["tau"], by.get("tau_rate")
        assert isinstance(tau, TorqueBound)
        add("tau", U, tau.lo, tau.hi)
        if isinstance(slew, SlewBound):
            r = slew.rate
            add("tau_rate", ca.diff(U, 1, 1) / ca.repmat(ca.diff(tgrid, 1, 1), U.shape[0], 1), -r, r)

    def _segment_map(self, model, law, N: int, n_seg: int) -> ca.Function:
        """``(x_start, s0, p, T) -> X (nx, n_seg)``: the states after each of n_seg steps of
        ``dx/ds = T f(x, tau(s T))`` from s = s0 (one Function for every segment, so the
        generated code holds it once)."""
        x = ca.SX.sym("x", model.nx)
        sv, T = ca.SX.sym("s"), ca.SX.sym("T")
        p = ca.SX.sym("p", law.n_params)
        rhs = T * model.ode(x, law.expr(sv * T, p, T))
        f = ca.Function("f_s", [x, sv, p, T], [rhs], ["x", "s", "p", "T"], ["dxds"])
        xs, s0, pm, Tm = ca.MX.sym("x", model.nx), ca.MX.sym("s0"), ca.MX.sym("p", law.n_params), ca.MX.sym("T")
        hs = 1.0 / N
        if self.settings.integrator == "rk4":
            step = ca.Function(
                "rk4_step", [x, sv, p, T], [rk4_step(f, x, sv, p, T, hs)], ["x", "s", "p", "T"], ["xnext"]
            )
            srow = s0 + ca.DM(np.arange(n_seg) * hs).T
            X = step.mapaccum("rk4_segment", n_seg)(xs, srow, ca.repmat(pm, 1, n_seg), ca.repmat(Tm, 1, n_seg))
        else:  # local time r = s - s0 in [0, n_seg / N], s0 a parameter
            r, s0s = ca.SX.sym("r"), ca.SX.sym("s0")
            dae = {"x": x, "t": r, "p": ca.vertcat(p, T, s0s), "ode": ca.substitute(rhs, sv, s0s + r)}
            opts = {"abstol": self.settings.atol, "reltol": self.settings.rtol, "max_num_steps": 100000}
            F = ca.integrator("cvodes_segment", "cvodes", dae, 0.0, np.arange(1, n_seg + 1) * hs, opts)
            X = F(x0=xs, p=ca.vertcat(pm, Tm, s0))["xf"]
        return ca.Function("segment", [xs, s0, pm, Tm], [X], ["x0", "s0", "p", "T"], ["X"])

    def initial_w(self, z0: np.ndarray, states=None) -> np.ndarray:
        """A start from genes ``z0``: the segment states from ``states(t) -> (nx, n)`` (e.g.
        the motion along the path), else from the single-shooting rollout of ``z0``; each
        epigraph variable at its peak's value there."""
        z0 = np.clip(np.asarray(z0, dtype=float), self.enc.lower, self.enc.upper)
        w = np.concatenate([z0, np.zeros(self.n_S), np.zeros(len(self.peak))])
        if self.M > 1 and states is not None:
            T = float(np.asarray(self.param_fn(z0)[1]).ravel()[0])
            ts = np.arange(1, self.M) * self.n_seg * T / self.N
            w[self.n_z : self.n_z + self.n_S] = self.problem.model.normalize_state(states(ts)).T.ravel()
        elif self.M > 1:  # the starts of segments 2..M from a rollout (segments chained)
            for _ in range(self.M - 1):
                X = np.asarray(self.motion(w)[0])
                w[self.n_z : self.n_z + self.n_S] = X[:, self.n_seg : self.N : self.n_seg].T.ravel()
        if self.peak:
            g = np.asarray(self.g_fn(w)).ravel()
            names = np.array(self.g_names)
            for k, t in enumerate(self.peak):
                rows = names == f"epigraph:{t.name}"
                excess = np.maximum(g[rows] - self.ubg[rows], self.lbg[rows] - g[rows])
                val = t.epigraph_level(
                    self.problem.objective,
                    signed_error(self.problem.path),
                    float(np.max(excess)) if excess.size else 0.0,
                )
                w[self.n_z + self.n_S + k] = max(val, 0.0) * 1.01 + 1e-6
        return w


def _add_grid(add, name: str, rows, lo, hi, per_row: bool = False) -> None:
    """``add`` the rows (k, n) of a block on the n grid points, with bounds lo, hi: scalars,
    one per point (n,) (a constraint's ``nlp_bounds``) or, ``per_row``, one per row (k,) (a
    peak term's ``peak_rows``); rows free on both sides (a path tolerance before its join time)
    are left out."""
    shape = rows.shape
    lo, hi = (
        (np.broadcast_to(np.reshape(b, (-1, 1)) if per_row and np.ndim(b) else b, shape).ravel(order="F"))
        for b in (lo, hi)
    )
    keep = ~(np.isneginf(lo) & np.isposinf(hi))
    if keep.all():
        add(name, rows, lo, hi)
    else:
        add(name, ca.vec(rows)[np.flatnonzero(keep).tolist()], lo[keep], hi[keep])


def _integrand_function(term, objective, model, spec) -> ca.Function:
    """``(x, u, t, T) -> a``: the ``integral`` or ``rms`` term's integrand at one grid point."""
    x, u = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu)
    t, T = ca.SX.sym("t"), ca.SX.sym("T")
    power, _, _, err2, errs = point_function(model, spec, ())(x, u, t, T)
    q = PointQuantities(power, u, err2, errs, signed_error(spec), x)
    return ca.Function(
        f"integrand_{term.name}", [x, u, t, T], [term.integrand(objective, q)], ["x", "u", "t", "T"], ["a"]
    )

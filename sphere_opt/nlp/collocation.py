"""Direct collocation NLP of a Problem, built once per :class:`Structure`.

Decision variables (all scaled, ``x = s * z``): the states at the mesh points Zk (nz, N+1) and
at the collocation points Zc (nz, N d), the controls W (nw, N), held constant on each interval,
the final time T when it is free (a parameter when fixed), an epigraph variable ``e_<term>`` for
each peak objective term (a peak power, a max path error) and slack variables ``s_<term>``
(n, N d) for each abs-integral term (energy; ``sphere_opt.core.objectives``). T and the epigraph
variables have one copy per interval, chained by equalities: a single variable shared by every
interval would be a dense column of the KKT matrix. With a slew limit the torques are states (nz = nx + nu) and
W their rates; otherwise W are the torques themselves.

Constraints are stacked in named blocks (:attr:`Transcription.blocks`), so a failed solve can
name what is violated. Every number of the problem is a bound or a parameter: the NLP is built
once and solved again for other numbers.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..core import objectives
from ..core.objectives import PointQuantities
from ..dynamics import background
from ..dynamics.compile import NLP_FLAGS, cached_library, compile_functions
from ..models.base import Model
from .layout import Layout
from .local import DERIVATIVE_NAMES, LocalNLP
from .scheme import make_scheme
from .structure import Structure
from .terms import accumulators, collocation_terms

BUILDS = ("auto", "local", "codegen", "expand", "mx")
# ``auto`` running local derivatives compiles them in the background once the solves of the NLP
# have spent this long [s] evaluating them in CasADi's virtual machine: after one solve of a full-
# model circle (3-10 s each), after 10-50 re-solves of a planar problem (0.01-0.05 s each)
BACKGROUND_MIN_EVAL_S = 0.5


@dataclass(frozen=True)
class Block:
    """A block of constraint rows: ``name`` (e.g. ``dynamics``, ``bc:x@T``, ``power``), its
    offset and length in g, and for point blocks the number of rows per point. ``owner``: the
    constraint (its shape, ``sphere_opt.core.constraints``) whose part ``part`` the rows are, its
    bounds the problem's numbers; or None, and then the rows' bounds are the fixed ``lo``, ``hi``
    (the dynamics, the chains, an objective term's epigraph or slack rows)."""

    name: str
    start: int
    n: int
    per_point: int = 0
    owner: object = None
    part: int = 0
    lo: object = None
    hi: object = None


class Transcription:
    """The NLP and its IPOPT solver for one structure (see the module docstring).

    Args:
        st: the structure. model: the model it names. spec: the problem's PathSpec (only its
            structural parts are used; its numbers come per solve).
    """

    def __init__(self, st: Structure, model: Model, spec):
        self.st, self.model, self.spec = st, model, spec
        nx, nu = model.nx, model.nu
        self.nx, self.nu = nx, nu
        self.nz = nx + (nu if st.continuous else 0)
        self.nw = nu
        self.scheme = make_scheme(st.scheme, st.degree)
        self.layout = Layout(st.N, self.scheme, st.continuous, st.extra_points)
        N, d, nz, nw = st.N, st.degree, self.nz, self.nw
        # every mesh point is a variable, also under Radau (where it equals the last collocation
        # point): eliminating them was measured to cost IPOPT iterations and save no time
        self.mesh_vars = N + 1
        terms = [objectives.get(k) for k in st.terms]
        self.peak_terms = tuple(t for t in terms if t.form(st.objective) == "peak")
        self.slack_terms = tuple(t for t in terms if t.form(st.objective) == "abs_integral")
        shapes = [("Zk", (nz, N + 1)), ("Zc", (nz, N * d)), ("W", (nw, N)), ("T", (1, N if st.free_T else 0))]
        shapes += [(self.peak_part(t), (1, N)) for t in self.peak_terms]
        shapes += [(self.slack_part(t), (self._abs_size(t), N * d)) for t in self.slack_terms]
        self._shapes, self._offset, o = dict(shapes), {}, 0
        for name, (r, c) in shapes:
            self._offset[name] = o
            o += r * c
        self.nv, self.np = o, len(objectives.TERMS) + nz + nw + 3
        self.blocks: list[Block] = []
        local_terms, outer = collocation_terms(self)
        self.ng = sum(b.n for b in self.blocks)
        self.V, self.P = V, P = ca.MX.sym("V", self.nv), ca.MX.sym("P", self.np)
        self.local = LocalNLP(self.nv, self.np, self.ng, len(accumulators()), local_terms, outer)
        self.functions = self.local.functions(V, P)
        f, g = self.functions["nlp"](V, P)
        acc = dict(zip(accumulators(), ca.vertsplit(self.functions["acc"](V, P))))
        T = P[-3] * V[self._offset["T"]] if st.free_T else P[-2]  # sT times the first copy, or the fixed pT
        values = {t.name: self._term_value(t, V, T, acc) for t in objectives.TERMS}
        self.term_names = tuple(k for k, v in values.items() if v is not None)
        self.terms_fn = ca.Function("terms", [V, P], [ca.vertcat(*[values[k] for k in self.term_names]), acc["regsq"]])
        self.g_fn = ca.Function("g", [V, P], [g])
        self.nlp = {"x": V, "p": P, "f": f, "g": g}
        self.solver = None
        self._restart, self._warm_solver = None, None  # make_solver's arguments; warm_solver's solver
        self._make_args = None  # make_solver's call, for upgrade
        # under build: auto running local derivatives: where their compiled library is to appear,
        # and (name, key, derivatives) of the background compile not yet started
        self.auto_library, self._job = None, None
        self.eval_time = 0.0  # [s] IPOPT has spent in this NLP's functions, over its solves in this process

    def _term_value(self, t, V, T, acc):
        """The NLP's value of objective term ``t`` (MX), or None when the NLP does not carry it:
        a peak term's epigraph variable (its first copy), T, an integral's quadrature (the RMS
        from a mean square), or an abs-integral term's slack quadrature."""
        st = self.st
        if t in self.peak_terms:
            return V[self._offset[self.peak_part(t)]]
        if t.form(st.objective) == "time":
            return T
        if t.needs_path and st.path is None:
            return ca.MX(0)
        if t.quadrature == "integral":
            return acc[t.name]
        if t.quadrature == "mean":
            return ca.sqrt(acc[t.name])
        if t in self.slack_terms:
            N = st.N
            B = np.repeat(np.tile(self.scheme.B, N), self._abs_size(t))
            return T / N * ca.dot(ca.DM(B), V[self.slack_index(t).ravel().tolist()])
        return None

    def _abs_size(self, t) -> int:
        """Rows of abs-integral term ``t`` at a point."""
        q = PointQuantities(ca.SX.sym("P", self.nu), ca.SX.sym("u", self.nu), ca.SX(0), ca.SX(0), False)
        return t.abs_rows(self.st.objective, q).numel()

    @staticmethod
    def peak_part(t) -> str:
        """The variable part of peak term ``t``'s epigraph variable."""
        return f"e_{t.name}"

    @staticmethod
    def slack_part(t) -> str:
        """The variable part of abs-integral term ``t``'s slacks."""
        return f"s_{t.name}"

    def slack_index(self, t) -> np.ndarray:
        """(N d, n) indices in V of term ``t``'s slacks at each collocation point."""
        r, c = self._shapes[self.slack_part(t)]
        return self._offset[self.slack_part(t)] + np.arange(r * c).reshape(c, r)

    # --- construction helpers (used by ``terms``) -------------------------------------------
    def var_size(self, name: str) -> int:
        r, c = self._shapes[name]
        return r * c

    def column_index(self, c: int) -> np.ndarray:
        """Indices in V of state column ``c`` (mesh points 0..N, then collocation points)."""
        N, nz = self.st.N, self.nz
        base = self._offset["Zk"] + c * nz if c <= N else self._offset["Zc"] + (c - N - 1) * nz
        return base + np.arange(nz)

    def add_block(self, name: str, n: int, per_point: int = 0, owner=None, part: int = 0, lo=None, hi=None) -> int:
        """Register the next block of rows (see :class:`Block`); returns its start."""
        start = sum(b.n for b in self.blocks)
        self.blocks.append(Block(name, start, n, per_point, owner, part, lo, hi))
        return start

    def interval_residuals(self, zk, zc, zn, w, T, sz, sw):
        """Collocation and continuity residuals of one interval (SX), scaled by the state scales:
        zk, zn (nz) the scaled mesh states at its ends, zc (nz, d) at its collocation points,
        w (nw) its scaled control, T the horizon [s]."""
        st, m, nx, d = self.st, self.model, self.nx, self.st.degree
        C, D = self.scheme.C, self.scheme.D
        h = T / st.N
        Z = ca.horzcat(zk, zc)
        res = []
        for j in range(d):
            dz = sum(C[r, j] * Z[:, r] for r in range(d + 1))  # h xdot / s
            xj = sz * zc[:, j]
            x, u = xj[:nx], (xj[nx:] if st.continuous else sw * w)
            if st.dynamics == "implicit":
                r = m.implicit(x, u, sz[:nx] * dz[:nx] / h) * h / sz[:nx]
            else:
                r = dz[:nx] - h * m.ode(x, u) / sz[:nx]
            if st.continuous:
                r = ca.vertcat(r, dz[nx:] - h * sw * w / sz[nx:])
            res.append(r)
        cont = sum(D[r] * Z[:, r] for r in range(d + 1)) - zn
        return ca.vertcat(*res, cont)

    # --- the solver ------------------------------------------------------------------------
    def make_solver(self, ipopt: dict, build: str, iteration_callback=None, progress: bool = False) -> ca.Function:
        """IPOPT on this NLP. ``build`` (see ``BUILDS``): ``local`` gives IPOPT the derivatives
        assembled from the terms' own (``local``), ``codegen`` the same compiled to C (cached on
        disk under the NLP's fingerprint, ``compile``), ``auto`` is ``codegen`` when that library
        is already cached and ``local`` otherwise (``self.build`` says which; then
        :meth:`compile_in_background` can make it for later solves), ``expand`` CasADi's
        AD of the whole NLP expanded to SX, ``mx`` CasADi's AD of the mapped MX graph.
        ``iteration_callback``: a casadi Callback IPOPT calls after every iteration
        (:class:`~sphere_opt.nlp.iterations.IpoptIterations`)."""
        self._make_args = (ipopt, build, iteration_callback)
        opts = {"ipopt": dict(ipopt), "print_time": False, "error_on_fail": False, "calc_lam_p": False}
        if iteration_callback is not None:
            opts["iteration_callback"] = iteration_callback
        self.build = build
        self._restart, self._warm_solver, self.auto_library, self._job = None, None, None, None
        if build in ("expand", "mx"):
            self.solver = ca.nlpsol("collocation", "ipopt", self.nlp, {**opts, "expand": build == "expand"})
            return self.solver
        name, key, so = f"nlp_{self.st.model}_{self.st.N}", None, None
        if build == "auto":
            key = self.local.fingerprint()
            so = cached_library(name, key, NLP_FLAGS)
            build = "codegen" if so is not None and so.exists() else "local"
        self.build = build
        if build == "codegen":  # the derivatives compiled (or loaded: then not even built); f and g
            # (cheap) stay in the VM, where IPOPT's interface can differentiate them
            fns = compile_functions(self.derivatives, DERIVATIVE_NAMES, name, key or self.local.fingerprint(),
                                    progress=progress)
        elif build == "local":
            fns = self.derivatives()
            if so is not None:  # auto without a cached library: compile_in_background may make it
                self.auto_library, self._job = so, (name, key, fns)
        else:
            raise ValueError(f"unknown NLP build {build!r}; choose one of {', '.join(BUILDS)}")
        fns = {"nlp": self.functions["nlp"], **fns}
        opts = {**opts, "grad_f": fns["grad_f"], "jac_g": fns["jac_g"], "hess_lag": fns["hess_lag"]}
        self.solver = ca.nlpsol("collocation", "ipopt", fns["nlp"], opts)
        self._restart = (fns["nlp"], opts)
        return self.solver

    def compile_in_background(self) -> bool | str:
        """Under ``build: auto`` running local derivatives: start compiling them into the disk
        cache in a background process (:mod:`~sphere_opt.dynamics.background`), once; True when
        started, the reason when a background compile of them failed less than a day ago (not
        tried again), else False. A later solve of this NLP (:meth:`compiled_since`), or a new
        process, loads them."""
        if self._job is None or not background.enabled():
            return False
        (name, key, fns), self._job = self._job, None
        why = background.failure(self.auto_library)
        if why is not None:
            return why
        return background.start([fns[k] for k in DERIVATIVE_NAMES], name, key, NLP_FLAGS) is not None

    def compiled_since(self) -> bool:
        """True when this NLP runs local derivatives under ``build: auto`` and their compiled library
        has since appeared in the disk cache (a background compile ended): :meth:`upgrade` loads it."""
        return self.auto_library is not None and self.auto_library.exists()

    def upgrade(self) -> None:
        """Make the solver again as :meth:`make_solver` did, now loading the compiled derivatives."""
        self.make_solver(*self._make_args)

    def warm_solver(self) -> ca.Function | None:
        """IPOPT on this NLP, as :attr:`solver`, but started from the primal-dual point it is
        given (``warm_start_init_point``: ``x0``, ``lam_x0``, ``lam_g0``); made on first use from
        the derivatives already built (``local`` and ``codegen``; None for ``expand`` and ``mx``,
        whose solver would differentiate the NLP again)."""
        if self._restart is None:
            return None
        if self._warm_solver is None:  # it shares the cold solver's functions (its cache): 1 ms instead of 7
            nlp, opts = self._restart
            self._warm_solver = ca.nlpsol("collocation_warm", "ipopt", nlp,
                                          {**opts, "cache": self.solver.cache(),
                                           "ipopt": {**opts["ipopt"], "warm_start_init_point": "yes"}})
        return self._warm_solver

    def derivatives(self) -> dict[str, ca.Function]:
        """grad_f, jac_g, hess_lag assembled from the terms (``local.LocalNLP.derivatives``)."""
        return self.local.derivatives(self.V, self.P)

    # --- packing ---------------------------------------------------------------------------
    def pack(self, **parts) -> np.ndarray:
        """Variable vector from named parts (Zk, Zc, W, T, and those of the objective terms:
        :meth:`peak_part`, :meth:`slack_part`); missing parts are zero."""
        out = []
        for name, shape in self._shapes.items():
            v = np.asarray(parts.get(name, np.zeros(shape)), dtype=float)
            out.append(np.broadcast_to(v, shape).ravel(order="F"))
        return np.concatenate(out)

    def unpack(self, v) -> dict[str, np.ndarray]:
        """Named parts of a variable vector (inverse of :meth:`pack`)."""
        v = np.asarray(v, dtype=float).ravel()
        return {name: v[self._offset[name]:self._offset[name] + r * c].reshape((r, c), order="F")
                for name, (r, c) in self._shapes.items()}

    def columns(self, parts: dict) -> np.ndarray:
        """Scaled states at every column (nz, n_cols) from unpacked parts."""
        return np.hstack([parts["Zk"], parts["Zc"]])

    def nlp_parameters(self, weights: dict[str, float], sz, sw, sT: float, T_fixed: float, reg: float) -> np.ndarray:
        """The NLP parameter vector p = [a weight per registered objective term (registry order), sz, sw, sT, pT, reg]."""
        return np.concatenate([[weights.get(t.name, 0.0) for t in objectives.TERMS], sz, sw, [sT, T_fixed, reg]])

    def block(self, name: str) -> Block | None:
        return next((b for b in self.blocks if b.name == name), None)

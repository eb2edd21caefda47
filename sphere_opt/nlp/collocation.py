"""Direct collocation NLP of a Problem: an immutable value built once per :class:`Structure`.

Decision variables (all scaled, ``x = s * z``; their order is the structure's): the states at
the mesh points Zk (nz, N+1) and at the collocation points Zc (nz, N d), the controls W (nw, N),
held constant on each interval, the final time T when it is free (a parameter when fixed), an
epigraph variable ``e_<term>`` for each peak objective term (a peak power, a max path error) and
slack variables ``s_<term>`` (n, N d) for each abs-integral term (energy;
``sphere_opt.core.objectives``). T and the epigraph variables have one copy per interval,
chained by equalities: a single variable shared by every interval would be a dense column of
the KKT matrix. With a slew limit the torques are states (nz = nx + nu) and W their rates;
otherwise W are the torques themselves.

Constraints are stacked in named blocks (:attr:`Transcription.blocks`, made with the terms in
``terms``), so a failed solve can name what is violated. Every number of the problem is a bound
or a parameter (:meth:`Transcription.bounds`, :meth:`Transcription.parameters`): the NLP is
built once and solved again for other numbers. :class:`IpoptSolver` is IPOPT on it, with what
its solves accumulate (the time spent in its functions, a background compile of them).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from numpy import ndarray

from ..core import objectives
from ..core.constraints import BoundsContext, SlewBound, TorqueBound, by_name, problem_constraints
from ..core.problem import Problem
from ..dynamics import background
from ..dynamics.compile import NLP_FLAGS, cached_library, compile_functions
from ..models.base import Model
from .assembly import DERIVATIVE_NAMES, SumOfTerms
from .iterations import IpoptIterations
from .structure import Structure
from .terms import Block, collocation_terms

INF = np.inf
BUILDS = ("auto", "local", "codegen", "expand", "mx")


@dataclass(frozen=True)
class Bounds:
    """The bounds of one solve: variables ``lbx``, ``ubx`` (nv,) (scaled) and constraint rows
    ``lbg``, ``ubg`` (ng,) (each block's own units)."""

    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray


@dataclass(frozen=True, eq=False)
class Transcription:
    """The NLP of one structure (module docstring), made by :func:`transcribe`.

    st: the structure. model: the model it names. blocks: the constraint rows, in order.
    nlp: CasADi's ``{"x", "p", "f", "g"}`` (MX, symbols V (nv,) and P (np,)). assembled: the
    NLP as a sum of local terms, whose derivatives it assembles. functions: ``nlp`` (x, p) ->
    (f, g) and ``acc`` (x, p) -> the accumulated sums. terms_fn: (x, p) -> (the value of each of
    ``term_names``, the regulariser's mean square).
    """

    st: Structure
    model: Model
    blocks: tuple[Block, ...]
    nlp: dict
    assembled: SumOfTerms
    functions: dict
    term_names: tuple[str, ...]
    terms_fn: ca.Function

    @property
    def nv(self) -> int:
        return self.st.nv

    @property
    def ng(self) -> int:
        return self.assembled.ng

    @property
    def np(self) -> int:
        return self.assembled.n_p

    def derivatives(self) -> dict[str, ca.Function]:
        """grad_f, jac_g, hess_lag assembled from the terms (``assembly.SumOfTerms.derivatives``)."""
        return self.assembled.derivatives(self.nlp["x"], self.nlp["p"])

    # --- the numbers of one solve --------------------------------------------------------
    # (ndarray: inside the class, ``np`` is the property above)
    def parameters(self, weights: dict[str, float], scales, T_fixed: float, reg: float) -> ndarray:
        """The parameter vector p = [a weight per registered objective term (registry order),
        the scales (``scales.z``, ``scales.w``, ``scales.T``), the fixed horizon [s], reg]."""
        return np.concatenate(
            [[weights.get(t.name, 0.0) for t in objectives.TERMS], scales.z, scales.w, [scales.T, T_fixed, reg]]
        )

    def bounds(self, problem: Problem, scales, T: float, angles: dict[str, tuple[float, float]]) -> Bounds:
        """The bounds of a solve of ``problem`` in ``scales``. Variables: the torque bound (and slew
        limit) on the controls or the torque states, the initial state, the horizon; epigraph and
        slack variables are >= 0. Rows, block by block, from the problem's constraint objects
        (``sphere_opt.core.constraints``); ``T`` [s] is used only for the join-time mask of the path
        tolerance (the guess of T when the horizon is free); ``angles`` are the angle bounds in
        force (``core.constraints.effective_angles``)."""
        st, nx, N = self.st, self.st.nx, self.st.N
        sz, sw = scales.z, scales.w
        cons = by_name(problem_constraints(problem))
        h = problem.horizon
        tau = cons["tau"]
        assert isinstance(tau, TorqueBound)
        lo, hi = tau.lo, tau.hi
        zl = np.full((st.nz, 1), -INF)
        zu = np.full((st.nz, 1), INF)
        if st.continuous:
            slew = cons["tau_rate"]
            assert isinstance(slew, SlewBound)  # a structure with torque states has a slew limit
            rate = slew.rate
            zl[nx:, 0], zu[nx:, 0] = lo / sz[nx:], hi / sz[nx:]
            wl, wu = -rate / sw, rate / sw
        else:
            wl, wu = lo / sw, hi / sw
        Zkl = np.tile(zl, (1, N + 1))
        Zku = np.tile(zu, (1, N + 1))
        x0 = problem.model.normalize_state(np.asarray(problem.x0, dtype=float))
        Zkl[:nx, 0] = Zku[:nx, 0] = x0 / sz[:nx]
        Tl, Tu = (h.T_min, h.T_max) if h.free else (0.0, 0.0)  # a fixed T is a parameter
        parts_l = dict(
            Zk=Zkl, Zc=np.tile(zl, (1, N * st.degree)), W=np.tile(np.reshape(wl, (-1, 1)), (1, N)), T=Tl / scales.T
        )
        parts_u = dict(
            Zk=Zku, Zc=np.tile(zu, (1, N * st.degree)), W=np.tile(np.reshape(wu, (-1, 1)), (1, N)), T=Tu / scales.T
        )
        for part in [st.peak_part(t) for t in st.peak_terms] + [st.slack_part(t) for t in st.slack_terms]:
            parts_l[part], parts_u[part] = 0.0, INF
        if "sweep" in st.shapes:  # the swept angle as a stage state (``Structure.staged``): 0 at the start
            parts_l["sweep"], parts_u["sweep"] = np.r_[0.0, np.full(N, -INF)], np.r_[0.0, np.full(N, INF)]

        cons = by_name(problem_constraints(problem, angles))
        ctx = BoundsContext(problem, st.point_t * T, st.signed_error)
        lbg, ubg = np.zeros(self.ng), np.zeros(self.ng)
        for blk in self.blocks:
            s = slice(blk.start, blk.start + blk.n)
            lo, hi = (blk.lo, blk.hi) if blk.owner is None else cons[blk.owner.name].nlp_bounds(ctx)[blk.part]
            lbg[s], ubg[s] = lo, hi
        return Bounds(st.pack(**parts_l), st.pack(**parts_u), lbg, ubg)

    def with_sweep_state(self, v: ndarray, p: ndarray) -> ndarray:
        """``v`` with the swept-angle states (``Structure.staged``, part ``sweep``) made consistent
        with its motion: sigma_0 = 0 and each interval's increments added up, so a start from a
        guess does not begin 2 pi off its own chain rows. Other NLPs: ``v`` unchanged."""
        st = self.st
        if "sweep" not in st.shapes:
            return v
        v = np.array(v, dtype=float)
        idx = st.index("sweep")
        v[idx] = 0.0
        blk = next(b for b in self.blocks if b.name == "chain:sweep")
        g = np.asarray(self.functions["nlp"](v, p)[1]).ravel()
        v[idx] = np.concatenate([[0.0], np.cumsum(-g[blk.start : blk.start + blk.n])])
        return v

    # --- naming what a point violates ----------------------------------------------------
    def violations(self, g, bounds: Bounds, T: float) -> list[tuple[float, str]]:
        """(violation, description) for every block with a violated row, worst first.

        Violations are in each block's own units (the dynamics and continuity rows in scaled state
        units); the description names the row: the interval and state for the dynamics, the time
        [s] of a path point (horizon ``T`` [s]).
        """
        st = self.st
        g = np.asarray(g, dtype=float).ravel()
        v = np.maximum(np.maximum(bounds.lbg - g, g - bounds.ubg), 0.0)
        out = []
        names = list(self.model.state_names) + [f"{n}(state)" for n in self.model.control_names][: st.nz - st.nx]
        t_con = st.point_t * T
        for b in self.blocks:
            vb = v[b.start : b.start + b.n]
            if vb.size == 0 or not np.max(vb) > 0:
                continue
            i = int(np.argmax(vb))
            if b.name == "dynamics":
                k, r = divmod(i, st.nz * st.degree)
                where = f" (interval {k}, {names[r % st.nz]})"
            elif b.name == "continuity":
                k, r = divmod(i, st.nz)
                where = f" (interval {k}, {names[r]})"
            elif b.per_point:
                where = f" (t = {t_con[i // b.per_point]:.3g} s)"
            else:
                where = ""
            out.append((float(vb[i]), f"{b.name}{where} by {vb[i]:.3g}"))
        return sorted(out, key=lambda z: -z[0])

    def worst_message(self, g, bounds: Bounds, T: float, n: int = 3, floor: float = 1e-6) -> str:
        """One line naming the ``n`` worst-violated constraint blocks (those violated by more than
        ``floor``, or else the worst one), or saying none is."""
        vs = self.violations(g, bounds, T)
        if not vs:
            return "no constraint violated"
        shown = [d for v, d in vs[:n] if v > floor] or [vs[0][1]]
        return "worst violated: " + ", ".join(shown)


def transcribe(st: Structure, model: Model, spec) -> Transcription:
    """The NLP of structure ``st``; ``model`` is the model it names, ``spec`` the problem's
    PathSpec (only its structural parts are used; its numbers come per solve)."""
    assembled, blocks = collocation_terms(st, model, spec)
    V, P = ca.MX.sym("V", assembled.nv), ca.MX.sym("P", assembled.n_p)
    functions = assembled.functions(V, P)
    f, g = functions["nlp"](V, P)
    acc = dict(zip(assembled.acc_names, ca.vertsplit(functions["acc"](V, P))))
    T = P[-3] * V[st.offset["T"]] if st.free_T else P[-2]  # sT times the first copy, or the fixed pT
    values = {t.name: _term_value(st, t, V, T, acc) for t in objectives.TERMS}
    term_names = tuple(k for k, v in values.items() if v is not None)
    terms_fn = ca.Function("terms", [V, P], [ca.vertcat(*[values[k] for k in term_names]), acc["regsq"]])
    return Transcription(
        st, model, tuple(blocks), {"x": V, "p": P, "f": f, "g": g}, assembled, functions, term_names, terms_fn
    )


def _term_value(st: Structure, t, V, T, acc):
    """The NLP's value of objective term ``t`` (MX), or None when the NLP does not carry it:
    a peak term's epigraph variable (its first copy), T, an integral's quadrature (the RMS
    from a mean square), or an abs-integral term's slack quadrature."""
    if t in st.peak_terms:
        return V[st.offset[st.peak_part(t)]]
    if t.form(st.objective) == "time":
        return T
    if t.needs_path and st.path is None:
        return ca.MX(0)
    if t.quadrature == "integral":
        return acc[t.name]
    if t.quadrature == "mean":
        return ca.sqrt(acc[t.name])
    if t in st.slack_terms:
        n = st.slack_rows[st.slack_terms.index(t)]
        B = np.repeat(np.tile(st.B, st.N), n)
        return T / st.N * ca.dot(ca.DM(B), V[st.slack_index(t).ravel().tolist()])
    return None


class IpoptSolver:
    """IPOPT on the NLP of a structure (its :class:`Transcription` ``tr``, made here by
    :func:`transcribe`; once per structure, kept by ``solvers.collocation``'s cache), and what its
    solves accumulate.

    ``build`` (see ``BUILDS``): ``local`` gives IPOPT the derivatives assembled from the terms'
    own (``assembly``), ``codegen`` the same compiled to C (cached on disk under the NLP's
    fingerprint, ``dynamics.compile``), ``auto`` is ``codegen`` when that library is already
    cached and ``local`` otherwise (:attr:`build` says which; then :meth:`compile_in_background`
    can make it for later solves), ``expand`` CasADi's AD of the whole NLP expanded to SX, ``mx``
    CasADi's AD of the mapped MX graph. ``iterations``: the one iteration callback of this NLP
    (stops IPOPT on SIGINT/SIGTERM, routes iterates to a solve's listeners).
    """

    solver: ca.Function
    build: str
    auto_library: Path | None
    _restart: tuple[ca.Function, dict[str, Any]] | None  # (nlp, options) of the solver, for warm_solver
    _warm: ca.Function | None
    _job: tuple[str, bytes, dict[str, ca.Function]] | None

    def __init__(self, st: Structure, model: Model, spec, ipopt: dict, build: str, progress: bool = False):
        self.tr = tr = transcribe(st, model, spec)
        self.iterations = IpoptIterations(tr.nv, tr.ng, tr.np)
        self._args = (ipopt, build, progress)
        self.eval_time = 0.0  # [s] IPOPT has spent in this NLP's functions, over its solves in this process
        self._make()

    def _make(self) -> None:
        ipopt, build, progress = self._args
        tr = self.tr
        opts: dict[str, Any] = {
            "ipopt": dict(ipopt),
            "print_time": False,
            "error_on_fail": False,
            "calc_lam_p": False,
            "iteration_callback": self.iterations,
        }
        self.build = build
        # under build: auto running local derivatives: where their compiled library is to appear,
        # and (name, key, derivatives) of the background compile not yet started
        self._restart, self._warm, self.auto_library, self._job = None, None, None, None
        if build in ("expand", "mx"):
            self.solver = ca.nlpsol("collocation", "ipopt", tr.nlp, {**opts, "expand": build == "expand"})
            return
        name, key, so = f"nlp_{tr.st.model}_{tr.st.N}", None, None
        if build == "auto":
            key = tr.assembled.fingerprint()
            so = cached_library(name, key, NLP_FLAGS)
            build = "codegen" if so is not None and so.exists() else "local"
        self.build = build
        if build == "codegen":  # the derivatives compiled (or loaded: then not even built); f and g
            # (cheap) stay in the VM, where IPOPT's interface can differentiate them
            fns = compile_functions(
                tr.derivatives, DERIVATIVE_NAMES, name, key or tr.assembled.fingerprint(), progress=progress
            )
        elif build == "local":
            fns = tr.derivatives()
            if so is not None:  # auto without a cached library: compile_in_background may make it
                assert key is not None  # so was looked up under auto, by the key
                self.auto_library, self._job = so, (name, key, fns)
        else:
            raise ValueError(f"unknown NLP build {build!r}; choose one of {', '.join(BUILDS)}")
        self._with_derivatives(fns, opts)

    def _with_derivatives(self, fns: dict[str, ca.Function], opts: dict[str, Any]) -> None:
        """Make :attr:`solver` from the derivatives ``fns`` (``grad_f``, ``jac_g``, ``hess_lag``)."""
        nlp = self.tr.functions["nlp"]
        opts = {**opts, "grad_f": fns["grad_f"], "jac_g": fns["jac_g"], "hess_lag": fns["hess_lag"]}
        self.solver = ca.nlpsol("collocation", "ipopt", nlp, opts)
        self._restart = (nlp, opts)

    @property
    def can_warm_start(self) -> bool:
        """Whether :meth:`warm_solver` gives a solver."""
        return self._restart is not None

    def warm_solver(self) -> ca.Function | None:
        """IPOPT on this NLP, as :attr:`solver`, but started from the primal-dual point it is
        given (``warm_start_init_point``: ``x0``, ``lam_x0``, ``lam_g0``); made on first use from
        the derivatives already built (``local`` and ``codegen``; None for ``expand`` and ``mx``,
        whose solver would differentiate the NLP again)."""
        if self._restart is None:
            return None
        if self._warm is None:  # it shares the cold solver's functions (its cache): 1 ms instead of 7
            nlp, opts = self._restart
            self._warm = ca.nlpsol(
                "collocation_warm",
                "ipopt",
                nlp,
                {**opts, "cache": self.solver.cache(), "ipopt": {**opts["ipopt"], "warm_start_init_point": "yes"}},
            )
        return self._warm

    def compile_in_background(self) -> bool | str:
        """Under ``build: auto`` running local derivatives: start compiling them into the disk
        cache in a background process (:mod:`~sphere_opt.dynamics.background`), once; True when
        started, the reason when a background compile of them failed less than a day ago (not
        tried again), else False. A later solve of this NLP (:meth:`compiled_since`), or a new
        process, loads them."""
        if self._job is None or not background.enabled():
            return False
        (name, key, fns), self._job = self._job, None
        assert self.auto_library is not None  # set with the job
        why = background.failure(self.auto_library)
        if why is not None:
            return why
        return background.start([fns[k] for k in DERIVATIVE_NAMES], name, key, NLP_FLAGS) is not None

    def compiled_since(self) -> bool:
        """True when this NLP runs local derivatives under ``build: auto`` and their compiled library
        has since appeared in the disk cache (a background compile ended): :meth:`upgrade` loads it."""
        return self.auto_library is not None and self.auto_library.exists()

    def upgrade(self) -> None:
        """Make the solver again as it was made, now loading the compiled derivatives."""
        self._make()

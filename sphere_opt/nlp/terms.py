"""The local pieces (:class:`~.assembly.Term`) of a collocation NLP, and its constraint blocks,
made from its :class:`~.structure.Structure` alone.

One term per kind of place, each a small SX Function mapped over its instances:

* ``interval`` (N): collocation residuals and continuity of interval k, and the regulariser's
  share of its control;
* ``chain_T`` and one ``chain_<term>`` per peak objective term (N - 1): the equalities chaining
  the per-interval copies of T and of the epigraph variables;
* ``bc0``, ``bcT`` (1): boundary conditions on torque-dependent report quantities;
* ``attitude`` (1): the three rows of the terminal attitude (``core.attitude.error_rows``);
* ``point`` (constraint points) and ``check`` (check points): the rows at a path point of every
  path constraint (``sphere_opt.core.constraints``: angles, powers, friction cone, power sums, path
  tolerance) and of every peak objective term (``sphere_opt.core.objectives``: its epigraph rows),
  in the order of their ``rank``;
* ``sweep`` (pairs of consecutive trajectory points): the atan2 increment of the swept angle,
  all adding into the one ``sweep`` row;
* ``quad`` (N d collocation points): the quadrature of the integral terms (objective and
  accumulators), and the slack rows of the abs-integral terms;
* ``objective`` (1): the terms read off one variable (a peak's epigraph variable, the final time T).

The rows keep the order of the :class:`Block` list returned with the terms; a block names its
constraint (or carries fixed bounds), which the bounds and the diagnostics read. Parameters
p = [a weight per registered objective term, sz, sw, sT, pT, reg] (:func:`n_parameters`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, cast

import casadi as ca
import numpy as np

from ..core import objectives
from ..core.constraints import AttitudeCondition, BoundaryCondition, Constraint, Sweep
from ..core.objectives import PointQuantities
from ..models.base import Model
from .assembly import SumOfTerms, make_term
from .point_functions import point_function, report_function
from .structure import Structure

RMS_EPS = 1e-12  # sqrt(MS + eps) when an RMS path error is one of several objective terms
INF = np.inf


def accumulators() -> tuple[str, ...]:
    """Names of the accumulated sums: each registered term with a quadrature, then ``regsq``."""
    return tuple(t.name for t in objectives.TERMS if t.quadrature) + ("regsq",)


def n_parameters(st: Structure) -> int:
    """Length of the parameter vector p (module docstring)."""
    return len(objectives.TERMS) + st.nz + st.nw + 3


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
    owner: Constraint | None = None
    part: int = 0
    lo: Any = None  # a float, or an array (one entry per row), as a core.constraints.Interval's ends
    hi: Any = None


class _Vars:
    """Local variables of one term: SX symbols with their global indices per instance."""

    def __init__(self, M: int):
        self.M = M
        self.syms: list[ca.SX] = []
        self.idx: list[np.ndarray] = []

    def add(self, name: str, idx) -> ca.SX:
        idx = np.asarray(idx, dtype=int).reshape(self.M, -1)
        s = ca.SX.sym(name, idx.shape[1])
        self.syms.append(s)
        self.idx.append(idx)
        return s

    def v(self) -> ca.SX:
        return ca.vertcat(*self.syms) if self.syms else ca.SX(0, 1)

    def index(self) -> np.ndarray:
        return np.hstack(self.idx) if self.idx else np.zeros((self.M, 0), dtype=int)


def interval_residuals(st: Structure, model: Model, zk, zc, zn, w, T, sz, sw):
    """Collocation and continuity residuals of one interval (SX), scaled by the state scales:
    zk, zn (nz) the scaled mesh states at its ends, zc (nz, d) at its collocation points,
    w (nw) its scaled control, T the horizon [s]."""
    nx, d, C, D = st.nx, st.degree, st.C, st.D
    h = T / st.N
    Z = ca.horzcat(zk, zc)
    res = []
    for j in range(d):
        dz = cast(ca.SX, sum(C[r, j] * Z[:, r] for r in range(d + 1)))  # h xdot / s (sum's start 0: not typed SX)
        xj = sz * zc[:, j]
        x, u = xj[:nx], (xj[nx:] if st.continuous else sw * w)
        if st.dynamics == "implicit":
            r = model.implicit(x, u, sz[:nx] * dz[:nx] / h) * h / sz[:nx]
        else:
            r = dz[:nx] - h * model.ode(x, u) / sz[:nx]
        if st.continuous:
            r = ca.vertcat(r, dz[nx:] - h * sw * w / sz[nx:])
        res.append(r)
    cont = sum(D[r] * Z[:, r] for r in range(d + 1)) - zn
    return ca.vertcat(*res, cont)


def collocation_terms(st: Structure, model: Model, spec) -> tuple[SumOfTerms, list[Block]]:
    """(the NLP as a sum of terms, its blocks of constraint rows in order) of structure ``st``;
    ``model`` is the model it names, ``spec`` the problem's PathSpec, of which only the
    structural parts are used. The NLP's ``outer`` (a, p) -> f is the objective part that is not
    a sum (an RMS term among other terms)."""
    N, d, nx, nz, nw = st.N, st.degree, st.nx, st.nz, st.nw
    obj = st.objective
    off = st.offset
    signed = st.signed_error
    M, Mc = st.point_t.size, st.con_cols.size
    pt_path = point_function(model, spec if st.path is not None else None, st.angle_names)
    pt_quad = point_function(model, spec if st.path is not None else None, ())
    # the sources of a path point's rows, in row order: the path constraints and the peak terms
    ranked = [(c.rank, c) for c in st.path_constraints] + [(t.rank, t) for t in st.peak_terms]
    sources = [z for _, z in sorted(ranked, key=lambda z: z[0])]
    blocks: list[Block] = []
    start: dict[str, int] = {}

    def block(name, n, per_point=0, owner=None, part=0, lo=None, hi=None):
        start[name] = sum(b.n for b in blocks)
        blocks.append(Block(name, start[name], n, per_point, owner, part, lo, hi))

    def quantities(x, u, t, T, pt=pt_path, angle_names=st.angle_names):
        power, angles, _, err2, errs = pt(x, u, t, T)
        return PointQuantities(power, u, err2, errs, signed, x, {n: angles[j] for j, n in enumerate(angle_names)})

    def rows_at(q, e_of):
        """[(block, rows, owner, part, lo, hi)] of every point source at a point: a constraint's
        parts (their bounds the problem's), a peak term's rows (fixed bounds lo, hi); e_of(term)
        is the term's epigraph variable."""
        out = []
        for s in sources:
            if isinstance(s, objectives.ObjectiveTerm):
                r, lo, hi = s.peak_rows(obj, q, e_of(s))
                out.append((s.name, r, None, 0, lo, hi))
            else:
                out += [(name, fn(q, model), s, k, None, None) for k, (name, fn) in enumerate(s.parts)]
        return out

    block("dynamics", N * d * nz, lo=0.0, hi=0.0)
    block("continuity", N * nz, lo=0.0, hi=0.0)
    if st.free_T:
        block("chain:T", N - 1, lo=0.0, hi=0.0)
    bcs = {at: [BoundaryCondition(n, at) for n in names] for names, at in ((st.bc0, "0"), (st.bcT, "T"))}
    for at in ("0", "T"):
        for bc in bcs[at]:
            block(bc.name, 1, owner=bc)
    attitude = AttitudeCondition(st.attitude) if st.attitude else None
    if attitude is not None:
        block(attitude.name, 3, owner=attitude)
    probe = rows_at(
        quantities(ca.SX.sym("x", nx), ca.SX.sym("u", st.nu), ca.SX.sym("t"), ca.SX.sym("T")), lambda t: ca.SX.sym("e")
    )
    for name, r, owner, part, lo, hi in probe:
        n = r.numel()
        if owner is not None:
            block(name, M * n, n, owner, part)
        else:
            block(name, M * n, n, lo=np.tile(np.broadcast_to(lo, (n,)), M), hi=np.tile(np.broadcast_to(hi, (n,)), M))
            block(f"chain:{name}", N - 1, lo=0.0, hi=0.0)
    staged_sweep = st.sweep and st.staged
    if staged_sweep:  # sigma_{k+1} - sigma_k - (interval k's increments) = 0, then sigma_N is the sweep
        block("chain:sweep", N, lo=0.0, hi=0.0)
    if st.sweep:
        block("sweep", 1, owner=Sweep())
    n_abs = {t.name: n for t, n in zip(st.slack_terms, st.slack_rows)}
    for t in st.slack_terms:  # sigma - a >= 0 and sigma + a >= 0 at every collocation point
        block(t.name, N * d * 2 * n_abs[t.name], 2 * n_abs[t.name], lo=0.0, hi=INF)

    p = ca.SX.sym("p", n_parameters(st))
    n_terms = len(objectives.TERMS)
    w_of = {t.name: p[i] for i, t in enumerate(objectives.TERMS)}
    sz, sw = p[n_terms : n_terms + nz], p[n_terms + nz : n_terms + nz + nw]
    sT, pT, reg = p[-3], p[-2], p[-1]
    na = len(accumulators())
    col = np.array([st.column_index(c) for c in range(st.n_cols)])  # (n_cols, nz)
    wi = off["W"] + np.arange(N * nw).reshape(N, nw)
    one = {k: st.index(k) for k in ["T"] + [st.peak_part(t) for t in st.peak_terms]}
    none = ca.SX(0, 1)
    terms = []

    def horizon(loc, ctrl):
        return sT * loc.add("T", one["T"][ctrl]) if st.free_T else pT

    def control(loc, x_scaled, ctrl):
        return x_scaled[nx:] if st.continuous else sw * loc.add("w", wi[ctrl])

    # --- intervals: collocation residuals, continuity, the regulariser --------------------------
    ks = np.arange(N)
    loc = _Vars(N)
    zk = loc.add("zk", col[ks])
    zc = loc.add("zc", col[N + 1 + ks[:, None] * d + np.arange(d)].reshape(N, -1))
    zn = loc.add("zn", col[ks + 1])
    w = loc.add("w", wi[ks])
    T = horizon(loc, ks)
    res = interval_residuals(st, model, zk, ca.reshape(zc, nz, d), zn, w, T, sz, sw)
    rows = np.hstack(
        [
            start["dynamics"] + ks[:, None] * nz * d + np.arange(nz * d),
            start["continuity"] + ks[:, None] * nz + np.arange(nz),
        ]
    )
    regsq = ca.sumsqr(w) / (N * nw)
    terms.append(
        make_term(
            "interval",
            loc.v(),
            p,
            none,
            res,
            reg * regsq,
            ca.vertcat(*([0] * (na - 1)), regsq),
            loc.index(),
            rows,
            np.zeros((N, 0)),
        )
    )

    # --- chains of the per-interval copies ------------------------------------------------------
    for k, chain in [("T", "chain:T")] + [(st.peak_part(t), f"chain:{t.name}") for t in st.peak_terms]:
        if one[k].size and chain in start:
            loc = _Vars(N - 1)
            a = loc.add("a", one[k][:-1])
            b = loc.add("b", one[k][1:])
            terms.append(
                make_term(
                    f"chain_{k}",
                    loc.v(),
                    p,
                    none,
                    b - a,
                    0,
                    ca.SX.zeros(na),
                    loc.index(),
                    start[chain] + np.arange(N - 1),
                    np.zeros((N - 1, 0)),
                )
            )

    # --- boundary conditions --------------------------------------------------------------------
    def state_at(loc: _Vars, at: str) -> ca.SX:
        """The scaled-back state at t = 0 or T as local variables of ``loc``; at T under ``st.staged``
        the last interval's end, sum_r D[r] X_r (every row then reads one stage)."""
        if at == "T" and st.staged:
            ends = [N - 1] + [st.coll_col(N - 1, j) for j in range(d)]
            return sz * ca.mtimes(ca.reshape(loc.add("z", col[ends].reshape(1, -1)), nz, d + 1), ca.DM(st.D))
        return sz * loc.add("z", col[[0 if at == "0" else N]])

    for names, i_ctrl, at in ((st.bc0, 0, "0"), (st.bcT, N - 1, "T")):
        if names:
            loc = _Vars(1)
            xs = state_at(loc, at)
            r = report_function(model, names)(xs[:nx], control(loc, xs, [i_ctrl]))
            terms.append(
                make_term(
                    f"bc{at}",
                    loc.v(),
                    p,
                    none,
                    r,
                    0,
                    ca.SX.zeros(na),
                    loc.index(),
                    [[start[b.name] for b in bcs[at]]],
                    np.zeros((1, 0)),
                )
            )

    if attitude is not None:
        assert model.quat_slice is not None  # a Problem with an attitude has a quaternion
        loc = _Vars(1)
        xs = state_at(loc, "T")
        terms.append(
            make_term(
                "attitude",
                loc.v(),
                p,
                none,
                attitude.rows(xs[model.quat_slice]),
                0,
                ca.SX.zeros(na),
                loc.index(),
                [start[attitude.name] + np.arange(3)],
                np.zeros((1, 0)),
            )
        )

    # --- path points (constraint points, then check points) -------------------------------------
    i_pts = np.arange(M)
    cols_c, wts_c = st.interval_reads if st.staged else (st.con_cols[:, None], np.ones((Mc, 1)))
    n_extra = M - Mc
    if n_extra:
        kk = st.point_ctrl[Mc:]
        cols_e = np.hstack([kk[:, None], N + 1 + kk[:, None] * d + np.arange(d)])
        wts_e = st.selection[cols_e, Mc + np.arange(n_extra)[:, None]]
    for name, sel, cols, weights in (
        ("point", slice(0, Mc), cols_c, wts_c),
        ("check", slice(Mc, M), cols_e if n_extra else None, wts_e if n_extra else None),
    ):
        ii = i_pts[sel]
        if ii.size == 0:
            continue
        assert cols is not None and weights is not None  # check points are there only when n_extra
        ctrl = st.point_ctrl[sel]
        loc = _Vars(ii.size)
        Zs = ca.reshape(loc.add("z", col[cols].reshape(ii.size, -1)), nz, cols.shape[1])
        c = ca.SX.sym("c", 1 + cols.shape[1])  # [t / T, interpolation weights]
        xs = sz * ca.mtimes(Zs, c[1:])
        u = control(loc, xs, ctrl)
        T = horizon(loc, ctrl)
        at_point = rows_at(
            quantities(xs[:nx], u, c[0] * T, T),
            lambda t, loc=loc, ctrl=ctrl: loc.add(st.peak_part(t), one[st.peak_part(t)][ctrl]),
        )
        r = [rk for _, rk, *_ in at_point]
        rr = [start[b] + ii[:, None] * rk.numel() + np.arange(rk.numel()) for b, rk, *_ in at_point]
        if r:
            data = np.hstack([st.point_t[sel][:, None], weights])
            terms.append(
                make_term(name, loc.v(), p, c, ca.vertcat(*r), 0, ca.SX.zeros(na), loc.index(), np.hstack(rr), data)
            )

    # --- swept angle: one atan2 increment per pair of consecutive trajectory points -------------
    if staged_sweep:  # per interval: its points, then its end off the polynomial (``Structure.staged``)
        loc = _Vars(N)
        Z = ca.reshape(loc.add("z", col[np.hstack([ks[:, None], N + 1 + ks[:, None] * d + np.arange(d)])]), nz, d + 1)
        sig = st.index("sweep")
        s0, s1 = loc.add("s0", sig[:-1]), loc.add("s1", sig[1:])
        inner = [j + 1 for j in range(d) if st.tau[j] < 1 - 1e-12]
        pts = [Z[:, j] for j in [0] + inner] + [ca.mtimes(Z, ca.DM(st.D))]
        xy = []
        for z in pts:
            xs = sz * z
            xy.append(pt_quad(xs[:nx], control(loc, xs, ks), 0, 1)[2])
        inc = sum(
            spec.path.swept_angle(ca.vertcat(a[0], b[0]), ca.vertcat(a[1], b[1])) for a, b in zip(xy[:-1], xy[1:])
        )
        terms.append(
            make_term(
                "sweep_chain",
                loc.v(),
                p,
                none,
                s1 - s0 - inc,
                0,
                ca.SX.zeros(na),
                loc.index(),
                start["chain:sweep"] + ks[:, None],
                np.zeros((N, 0)),
            )
        )
        loc = _Vars(1)
        end = loc.add("s", sig[[-1]])
        terms.append(
            make_term(
                "sweep", loc.v(), p, none, end, 0, ca.SX.zeros(na), loc.index(), [[start["sweep"]]], np.zeros((1, 0))
            )
        )
    elif st.sweep:
        Mt = st.traj_cols.size
        loc = _Vars(Mt - 1)
        xy = []
        for side, sl in (("a", slice(0, Mt - 1)), ("b", slice(1, Mt))):
            xs = sz * loc.add("z" + side, col[st.traj_cols[sl]])
            _, _, q, _, _ = pt_quad(xs[:nx], control(loc, xs, st.traj_ctrl[sl]), 0, 1)
            xy.append(q)
        r = spec.path.swept_angle(ca.vertcat(xy[0][0], xy[1][0]), ca.vertcat(xy[0][1], xy[1][1]))
        terms.append(
            make_term(
                "sweep",
                loc.v(),
                p,
                none,
                r,
                0,
                ca.SX.zeros(na),
                loc.index(),
                np.full((Mt - 1, 1), start["sweep"]),
                np.zeros((Mt - 1, 0)),
            )
        )

    # --- quadrature over the collocation points: the integral terms, and the slack rows ---------
    q_idx = np.arange(N * d)
    ctrl = st.coll_ctrl
    loc = _Vars(q_idx.size)
    xs = sz * loc.add("z", col[N + 1 + q_idx])
    u = control(loc, xs, ctrl)
    T = horizon(loc, ctrl)
    c = ca.SX.sym("c", 2)  # [t / T, quadrature weight B_j]
    q = quantities(xs[:nx], u, c[0] * T, T, pt_quad, ())
    several = len(st.terms) > 1
    acc = []
    f: ca.SX | int = 0
    for t in objectives.TERMS:
        if not t.quadrature:
            continue
        a = c[1] * T * t.integrand(obj, q) / N if t.quadrature == "integral" else c[1] * t.integrand(obj, q) / N
        acc.append(a)
        if t.name in st.terms and (t.form(obj) == "integral" or (t.form(obj) == "rms" and not several)):
            f = f + w_of[t.name] * a  # a single rms term: minimising the mean square minimises the RMS
    r_slack, rr_slack = [], []
    for t in st.slack_terms:
        a = t.abs_rows(obj, q)
        sigma = loc.add(st.slack_part(t), st.slack_index(t))
        f = f + w_of[t.name] * c[1] * T * ca.sum1(sigma) / N
        r_slack.append(ca.vertcat(sigma - a, sigma + a))
        n = 2 * n_abs[t.name]
        rr_slack.append(start[t.name] + q_idx[:, None] * n + np.arange(n))
    terms.append(
        make_term(
            "quad",
            loc.v(),
            p,
            c,
            ca.vertcat(*r_slack) if r_slack else none,
            f,
            ca.vertcat(*acc, 0),
            loc.index(),
            np.hstack(rr_slack) if rr_slack else np.zeros((q_idx.size, 0)),
            np.column_stack([st.t_coll, np.tile(st.B, N)]),
        )
    )

    # --- terms read off one variable ------------------------------------------------------------
    loc = _Vars(1)
    f = 0
    for t in objectives.TERMS:
        if t.name not in st.terms:
            continue
        if t.form(obj) == "peak":
            f = f + w_of[t.name] * loc.add(st.peak_part(t), one[st.peak_part(t)][:1])
        elif t.form(obj) == "time":
            f = f + w_of[t.name] * horizon(loc, [0])
    terms.append(
        make_term(
            "objective", loc.v(), p, none, none, f, ca.SX.zeros(na), loc.index(), np.zeros((1, 0)), np.zeros((1, 0))
        )
    )

    outer = None
    rms = [t for t in objectives.TERMS if t.name in st.terms and t.form(obj) == "rms"]
    if rms and several:
        a = ca.SX.sym("a", na)
        names = accumulators()
        f = sum(w_of[t.name] * ca.sqrt(a[names.index(t.name)] + RMS_EPS) for t in rms)
        outer = ca.Function("outer", [a, p], [f], ["a", "p"], ["f"])
    return SumOfTerms(st.nv, n_parameters(st), sum(b.n for b in blocks), accumulators(), terms, outer), blocks

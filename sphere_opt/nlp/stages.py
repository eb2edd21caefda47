"""The stage order of a collocation NLP: its variables and rows as the stages of an optimal
control problem, the layout a Riccati-recursion solver (fatrop, ``nlp.fatrop``) needs.

Stage k (0..N-1) holds the states x_k = [Zk[:, k], T_k, e_<term>_k ...] (the mesh state and the
per-interval copies of the free horizon and of the epigraph variables, carried as constant
states) and the controls u_k = [W[:, k], Zc of interval k, the interval's slacks]; stage N holds
x_N = Zk[:, N]. Stage k's rows are first its gap-closing rows x_{k+1} - F(x_k, u_k) = 0 (the
continuity rows, sign flipped, and the chains of the copies), in the order of x_{k+1}, then every
other row that reads only stage k's variables (the collocation residuals, the path points of
interval k, its slack rows, the boundary conditions).

The layout is a permutation of the NLP the structure defines (``nlp.structure``, ``nlp.terms``):
both solvers solve the same NLP. :func:`stage_layout` finds it from the terms' own sparsity, or
names the row or part that has no stage (a row over every interval, such as the swept angle; an
objective that is a function of sums over all intervals).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .collocation import Transcription


@dataclass(frozen=True)
class StageLayout:
    """A stage order: ``perm`` (nv,) the NLP variable at each stage-ordered position, ``rows``
    (ng,) the NLP row at each stage-ordered row, ``sign`` (ng,) +-1 that row's sign in the stage
    order; ``nx``, ``nu``, ``ng`` (N+1,) the sizes of each stage (fatrop's manual structure)."""

    N: int
    perm: np.ndarray
    rows: np.ndarray
    sign: np.ndarray
    nx: tuple[int, ...]
    nu: tuple[int, ...]
    ng: tuple[int, ...]

    @property
    def position(self) -> np.ndarray:
        """(nv,) the stage-ordered position of each NLP variable (inverse of ``perm``)."""
        out = np.empty_like(self.perm)
        out[self.perm] = np.arange(self.perm.size)
        return out

    @property
    def row_position(self) -> np.ndarray:
        out = np.empty_like(self.rows)
        out[self.rows] = np.arange(self.rows.size)
        return out


def _variable_stages(tr: Transcription) -> tuple[list[np.ndarray], list[np.ndarray], str]:
    """(x_k, u_k for k = 0..N: NLP indices) and the parts with no stage ('' if none)."""
    st = tr.st
    N, d, nw = st.N, st.d, st.nw
    copies = (["T"] if st.free_T else []) + [st.peak_part(t) for t in st.peak_terms]
    known = {"Zk", "Zc", "W", "T", "sweep"} | set(copies) | {st.slack_part(t) for t in st.slack_terms}
    unknown = [p for p in st.shapes if p not in known and st.size(p) > 0]
    xs, us = [], []
    for k in range(N + 1):
        x = [st.column_index(k)] + ([st.index("sweep")[k : k + 1]] if "sweep" in st.shapes else [])
        u: list[np.ndarray] = []
        if k < N:
            x += [st.index(p)[k : k + 1] for p in copies]
            u.append(st.index("W")[k * nw : (k + 1) * nw])
            u += [st.column_index(st.coll_col(k, j)) for j in range(d)]
            u += [st.slack_index(t)[k * d : (k + 1) * d].ravel() for t in st.slack_terms]
        xs.append(np.concatenate(x))
        us.append(np.concatenate(u) if u else np.zeros(0, dtype=int))
    return xs, us, ", ".join(unknown)


def _gap_targets(tr: Transcription) -> dict[int, tuple[int, float]]:
    """NLP row -> (the state x_{k+1} it closes, its sign): the continuity rows (D Z - z_{k+1}) and
    the chains (c_{k+1} - c_k) of the per-interval copies."""
    st = tr.st
    out: dict[int, tuple[int, float]] = {}
    for b in tr.blocks:
        if b.name == "continuity":
            for i in range(b.n):
                k, r = divmod(i, st.nz)
                out[b.start + i] = (int(st.column_index(k + 1)[r]), -1.0)
        elif b.name.startswith("chain:"):
            name = b.name.split(":", 1)[1]
            part = name if name in ("T", "sweep") else f"e_{name}"
            for i in range(b.n):
                out[b.start + i] = (int(st.index(part)[i + 1]), 1.0)
    return out


def _pairs(tr: Transcription, hessian: bool) -> tuple[np.ndarray, np.ndarray]:
    """Global (row, column) pairs of the Jacobian's structural nonzeros, or (column, column) of
    the Lagrangian Hessian's, from each term's own sparsity."""
    a, b = [], []
    for t in tr.assembled.terms:
        fn = t.fn
        v, p, c = (ca.SX.sym(n, fn.sparsity_in(i)) for i, n in enumerate(("v", "p", "c")))
        r, f, acc = fn(v, p, c)
        if hessian:
            lam = ca.SX.sym("lam", r.numel())
            la = ca.SX.sym("la", acc.numel())
            lr, lc = ca.hessian(f + ca.dot(lam, r) + ca.dot(la, acc), v)[0].sparsity().get_triplet()
            a.append(t.idx[:, lr].ravel())
        else:
            lr, lc = ca.jacobian(r, v).sparsity().get_triplet()
            a.append(t.rows[:, lr].ravel())
        b.append(t.idx[:, lc].ravel())
    cat = (lambda z: np.concatenate(z).astype(int)) if a else (lambda z: np.zeros(0, dtype=int))
    return cat(a), cat(b)


def stage_layout(tr: Transcription) -> StageLayout | str:
    """The stage order of ``tr``'s NLP (module docstring), or why it has none (one line)."""
    st = tr.st
    if tr.assembled.outer is not None:
        return "the objective is a function of sums over every interval (an RMS term among other terms)"
    xs, us, unknown = _variable_stages(tr)
    if unknown:
        return f"the variables {unknown} belong to no stage"
    stage = np.full(tr.nv, -1)
    for k, (x, u) in enumerate(zip(xs, us)):
        stage[x] = stage[u] = k
    if np.any(stage < 0):
        return "some variables belong to no stage"
    gaps = _gap_targets(tr)
    target = np.full(tr.ng, -1)
    for row, (v, _) in gaps.items():
        target[row] = v
    rj, cj = _pairs(tr, hessian=False)
    keep = target[rj] != cj  # a gap row's own x_{k+1} is its identity block, not a dependency
    lo, hi = np.full(tr.ng, st.N + 1), np.full(tr.ng, -1)
    np.minimum.at(lo, rj[keep], stage[cj[keep]])
    np.maximum.at(hi, rj[keep], stage[cj[keep]])
    lo = np.where(hi < 0, 0, lo)  # a row of no variable: stage 0
    hi = np.maximum(hi, lo)
    for row in np.nonzero(lo != hi)[0][:1]:
        blk = next(b for b in tr.blocks if b.start <= row < b.start + b.n)
        return f"the {blk.name!r} rows read the variables of more than one interval"
    for row, (v, _) in gaps.items():
        if stage[v] != lo[row] + 1:
            return f"gap-closing row {row} does not close the next stage"
    hr, hc = _pairs(tr, hessian=True)
    if np.any(stage[hr] != stage[hc]):
        return "the Lagrangian's Hessian couples variables of different intervals"
    rows, sign, ng = [], [], []
    gap_of = {v: row for row, (v, _) in gaps.items()}
    if any(int(v) not in gap_of for x in xs[1:] for v in x):
        return "a stage's state has no gap-closing row"
    for k in range(st.N + 1):
        if k < st.N:
            rows += [gap_of[int(v)] for v in xs[k + 1]]
            sign += [gaps[gap_of[int(v)]][1] for v in xs[k + 1]]
        own = [int(r) for r in np.nonzero((lo == k) & (target < 0))[0]]
        rows += own
        sign += [1.0] * len(own)
        ng.append(len(own))
    if len(rows) != tr.ng or len(set(rows)) != tr.ng:
        return "the gap-closing rows do not match the stages' states"
    perm = np.concatenate([np.concatenate([x, u]) for x, u in zip(xs, us)])
    return StageLayout(
        st.N,
        perm,
        np.asarray(rows, dtype=int),
        np.asarray(sign),
        tuple(x.size for x in xs),
        tuple(u.size for u in us),
        tuple(ng),
    )

"""An NLP written as a sum of small local pieces, with its derivatives assembled from theirs.

A :class:`Term` is one small SX Function ``(v[nloc], p[np], c[nc]) -> (r[nr], f, a[na])``
evaluated at M instances: instance k reads the variables ``V[idx[k]]``, the shared parameters
``p`` and its own constants ``c[k]``; it adds ``r`` to the constraint rows ``rows[k]``, ``f`` to
the objective and ``a`` to the accumulators (sums reported apart, e.g. the effort integral).

The constraints, objective and accumulators are the sums of every instance's outputs
(:meth:`SumOfTerms.functions`). Their derivatives need no AD of the whole NLP: each term's
gradient, constraint Jacobian and Lagrangian Hessian are computed symbolically on its own few
variables (an SX graph of one interval or one point), mapped over its instances, and their
nonzeros are added into the global sparse matrices by constant index maps (a sparse 0/1 matrix
times the stacked local nonzeros). A variable that occurs twice in one instance is handled by
the same sums. Building costs the symbolic derivatives of a handful of small functions, however
large N is; this replaces expanding the whole NLP to SX and differentiating that (seconds to
tens of seconds at N = 100-200 on the full model).

Only the upper triangle of the Hessian (in global numbering) is kept: a local entry (i, j)
lands at (idx[i], idx[j]) when idx[i] <= idx[j]; its mirror (j, i) covers the other case.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

DERIVATIVE_NAMES = {"grad_f": "nlp_grad_f", "jac_g": "nlp_jac_g", "hess_lag": "nlp_hess_l"}


@dataclass(frozen=True)
class Term:
    """A local piece of the NLP (module docstring). idx (M, nloc), rows (M, nr), data (M, nc)."""

    name: str
    fn: ca.Function
    idx: np.ndarray
    rows: np.ndarray
    data: np.ndarray

    @property
    def M(self) -> int:
        return self.idx.shape[0]


def make_term(name: str, v: ca.SX, p: ca.SX, c: ca.SX, r: ca.SX, f, a: ca.SX, idx, rows, data) -> Term:
    """A Term from SX expressions of its local variables ``v``, parameters ``p`` and constants ``c``."""
    fn = ca.Function(name, [v, p, c], [ca.vec(r), ca.SX(f), ca.vec(a)], ["v", "p", "c"], ["r", "f", "a"])
    M = np.asarray(idx).shape[0]
    return Term(
        name,
        fn,
        np.asarray(idx, dtype=int).reshape(M, v.numel()),
        np.asarray(rows, dtype=int).reshape(M, r.numel()),
        np.asarray(data, dtype=float).reshape(M, c.numel()),
    )


def _scatter(n_out: int, targets: np.ndarray) -> ca.DM:
    """Sparse (n_out, targets.size) 0/1 matrix adding entry q of a stacked vector into targets[q]."""
    q = np.arange(targets.size)
    return ca.DM(ca.Sparsity.triplet(n_out, targets.size, targets.tolist(), q.tolist()), 1.0)


def _accumulate(shape: tuple[int, int], r: np.ndarray, c: np.ndarray, keep: np.ndarray):
    """(sparsity, scatter matrix) of a global matrix whose entries (r[q], c[q]) (for q with
    keep[q]) are sums of stacked local nonzeros q."""
    r, c, q = r[keep].astype(np.int64), c[keep].astype(np.int64), np.nonzero(keep)[0]
    key = c.astype(np.int64) * shape[0] + r  # column-major order, as CasADi stores nonzeros
    uniq, pos = np.unique(key, return_inverse=True)
    sp = ca.Sparsity.triplet(shape[0], shape[1], (uniq % shape[0]).tolist(), (uniq // shape[0]).tolist())
    K = ca.DM(ca.Sparsity.triplet(uniq.size, keep.size, pos.tolist(), q.tolist()), 1.0)
    return sp, K


class SumOfTerms:
    """The NLP of a list of terms: ``nv`` variables, ``n_p`` parameters, ``ng`` rows, and the
    accumulators named ``acc_names`` (``na`` of them). :meth:`functions` gives the CasADi
    Functions IPOPT needs."""

    def __init__(
        self,
        nv: int,
        n_p: int,
        ng: int,
        acc_names: tuple[str, ...],
        terms: list[Term],
        outer: ca.Function | None = None,
    ):
        self.nv, self.n_p, self.ng, self.acc_names, self.na = nv, n_p, ng, tuple(acc_names), len(acc_names)
        self.terms = [t for t in terms if t.M > 0]
        self.outer = outer  # (a, p) -> f: an objective part that is a function of the sums

    def fingerprint(self) -> bytes:
        """Bytes that determine this NLP and its derivative Functions: the terms (their
        serialised Functions and index maps), the sizes, and this module's source (how the
        derivatives are assembled). The key of the compiled-code cache."""
        h = hashlib.sha256(Path(__file__).read_bytes())
        h.update(repr((self.nv, self.n_p, self.ng, self.na)).encode())
        for t in self.terms:
            h.update(t.name.encode() + t.fn.serialize().encode())
            for a in (t.idx, t.rows, t.data):
                h.update(repr(a.shape).encode() + np.ascontiguousarray(a).tobytes())
        if self.outer is not None:
            h.update(self.outer.serialize().encode())
        return h.digest()

    def _local(self, t: Term, V, P, fn: ca.Function, *extra):
        """Call ``fn`` (a derivative of ``t.fn``) on every instance of ``t``."""
        nloc = t.idx.shape[1]
        Vl = ca.reshape(V[t.idx.ravel().tolist()], nloc, t.M) if nloc else ca.MX(0, t.M)
        return fn.map(t.M)(Vl, P, ca.DM(t.data.T), *extra)

    def _sums(self, V, P):
        f, g, a = 0, ca.MX(self.ng, 1), ca.MX(self.na, 1)
        for t in self.terms:
            r, fk, ak = self._local(t, V, P, t.fn)
            f += ca.sum2(fk)
            if t.rows.size:
                g += ca.mtimes(_scatter(self.ng, t.rows.ravel()), ca.vec(r))
            a += ca.sum2(ak)
        return f, g, a

    def functions(self, V: ca.MX, P: ca.MX) -> dict[str, ca.Function]:
        """``nlp`` (x, p) -> (f, g) and ``acc`` (x, p) -> a (cheap: no derivatives)."""
        f, g, a = self._sums(V, P)
        if self.outer is not None:
            f += self.outer(a, P)
        return {
            "nlp": ca.Function("nlp", [V, P], [f, g], ["x", "p"], ["f", "g"]),
            "acc": ca.Function("acc", [V, P], [a], ["x", "p"], ["a"]),
        }

    def derivatives(self, V: ca.MX, P: ca.MX) -> dict[str, ca.Function]:
        """``grad_f``, ``jac_g`` and ``hess_lag``, with the names (:data:`DERIVATIVE_NAMES`),
        inputs and outputs CasADi's IPOPT interface expects."""
        f, g, a = self._sums(V, P)
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", self.ng)
        grad = ca.MX(self.nv, 1)
        jr, jc, jnz, hr, hc, hnz = [], [], [], [], [], []
        outer_in, la_sx = [ca.MX(0, 1)], ca.SX.sym("la", self.na if self.outer is not None else 0)
        if self.outer is not None:  # the outer function's gradient weighs each instance's a
            As = ca.SX.sym("A", self.na)
            ps = ca.SX.sym("p", self.n_p)
            phi = self.outer(As, ps)
            dphi = ca.Function("outer_grad", [As, ps], [ca.gradient(phi, As), ca.hessian(phi, As)[0]])
            la, d2phi = dphi(a, P)
            f += self.outer(a, P)
            outer_in = [la]
            ja_r, ja_c, ja_nz = [], [], []
        for t in self.terms:
            fn = t.fn
            v, p, c = (ca.SX.sym(n, fn.sparsity_in(i)) for i, n in enumerate(("v", "p", "c")))
            r, fk, ak = fn(v, p, c)
            fa = fk + ca.dot(la_sx, ak) if self.outer is not None else fk
            gl = ca.Function("grad_" + t.name, [v, p, c, la_sx], [ca.gradient(fa, v)])
            grad += ca.mtimes(_scatter(self.nv, t.idx.ravel()), ca.vec(self._local(t, V, P, gl, *outer_in)))
            if self.outer is not None:
                Jat = ca.jacobian(ak, v)
                # CasADi's stubs: vertcat has no overload for the SXElem list nonzeros() gives
                nz = ca.vertcat(*Jat.nonzeros())  # type: ignore[call-overload]
                ja_nz.append(ca.vec(self._local(t, V, P, ca.Function("jaca_" + t.name, [v, p, c], [nz]))))
                lr, lc = Jat.sparsity().get_triplet()
                ja_r.append(np.tile(np.asarray(lr, dtype=int), t.M))
                ja_c.append(t.idx[:, lc].ravel())
            Jt = ca.jacobian(r, v)
            # (the same stub gap)
            jl = ca.Function("jac_" + t.name, [v, p, c], [ca.vertcat(*Jt.nonzeros())])  # type: ignore[call-overload]
            jl_nz = self._local(t, V, P, jl)
            lr, lc = Jt.sparsity().get_triplet()
            jr.append(t.rows[:, lr].ravel())
            jc.append(t.idx[:, lc].ravel())
            jnz.append(ca.vec(jl_nz))
            lf, lg = ca.SX.sym("lf"), ca.SX.sym("lg", r.numel())
            Ht = ca.hessian(lf * fa + ca.dot(lg, r), v)[0]
            # (the same stub gap)
            hl = ca.Function("hess_" + t.name, [v, p, c, la_sx, lf, lg], [ca.vertcat(*Ht.nonzeros())])  # type: ignore[call-overload]
            lam_loc = ca.reshape(lam_g[t.rows.ravel().tolist()], r.numel(), t.M) if t.rows.size else ca.MX(0, t.M)
            hr_, hc_ = Ht.sparsity().get_triplet()
            hr.append(t.idx[:, hr_].ravel())
            hc.append(t.idx[:, hc_].ravel())
            hnz.append(ca.vec(self._local(t, V, P, hl, *outer_in, lam_f, lam_loc)))
        rj, cj, rh, ch = (np.concatenate(z) if z else np.zeros(0, dtype=int) for z in (jr, jc, hr, hc))
        sp_j, K_j = _accumulate((self.ng, self.nv), rj, cj, np.ones(rj.size, dtype=bool))
        sp_h, K_h = _accumulate((self.nv, self.nv), rh, ch, rh <= ch)
        J = ca.MX(sp_j, ca.mtimes(K_j, ca.vertcat(*jnz))) if jnz else ca.MX(self.ng, self.nv)
        H = ca.MX(sp_h, ca.mtimes(K_h, ca.vertcat(*hnz))) if hnz else ca.MX(self.nv, self.nv)
        if self.outer is not None:  # + lam_f Ja^T phi'' Ja: dense where the sums reach
            sp_a, K_a = _accumulate(
                (self.na, self.nv),
                np.concatenate(ja_r),
                np.concatenate(ja_c),
                np.ones(sum(z.size for z in ja_r), dtype=bool),
            )
            Ja = ca.MX(sp_a, ca.mtimes(K_a, ca.vertcat(*ja_nz)))
            H = H + ca.triu(lam_f * ca.mtimes(Ja.T, ca.mtimes(d2phi, Ja)))
        return {
            "grad_f": ca.Function("nlp_grad_f", [V, P], [f, grad], ["x", "p"], ["f", "grad_f_x"]),
            "jac_g": ca.Function("nlp_jac_g", [V, P], [g, J], ["x", "p"], ["g", "jac_g_x"]),
            "hess_lag": ca.Function(
                "nlp_hess_l", [V, P, lam_f, lam_g], [H], ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]
            ),
        }

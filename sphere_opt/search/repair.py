"""An optional pymoo ``Repair``: move each new candidate onto the terminal conditions.

Equality constraints on the end state (x, v, alpha, alpha_dot at T on the straight line) are a
thin manifold that a GA at the paper's budget rarely lands on. With ``repair: terminal`` every
candidate the GA creates (initial population and offspring) is first corrected by a few
Gauss-Newton steps on its terminal residuals before it is scored:

    r(z) = (q_k(T; z) - q_k*) / eps_k   for each terminal condition k (eps_k its tolerance),
    J    = dr/dz by forward differences (step ``1e-4`` of each gene's range) in one batched
           rollout: at every candidate (B (n_var + 1) rollouts) or, ``shared``, at the batch's
           first candidate only (B + n_var rollouts; the end state of the planar models is nearly
           linear in the knots, so one Jacobian serves the whole batch),
    z   <- clip(z - pinv(J) r, bounds), ``n_iter`` times reusing J (chord steps), each step
           kept only where it reduces max |r|.

pinv gives the least change of the genes that meets the conditions (to first order); the GA
then searches along the manifold. The corrected genes replace the offspring's (Lamarckian), and
the conditions remain constraints of the fitness, so a repair that does not converge is just an
infeasible candidate. Rollouts spent on repairs are counted apart (``repair_rollouts``).
Terminal conditions already met by pinned genes (tau at T) are left out. With a free horizon
the T gene is not moved: the GA chooses T, the repair fits the torque to it.
"""

from __future__ import annotations

import numpy as np
from pymoo.core.repair import Repair

from .fitness import BatchFitness


class TerminalRepair(Repair):
    def __init__(self, fitness: BatchFitness, n_iter: int = 3, rel_step: float = 1e-4, shared: bool = False):
        super().__init__()
        self.fitness, self.n_iter, self.rel_step, self.shared = fitness, n_iter, rel_step, shared
        pr, enc = fitness.problem, fitness.encoding
        s = fitness.settings
        pinned_T = {m for k, m in enumerate(enc.motors) if enc._value_slots(k)[1] in enc.pins}
        self.targets = {q: v for q, v in pr.terminal_conditions().items() if q not in pinned_T}
        self.eps = np.array([(s.bc_tol or {}).get(q, s.eq_tol) for q in self.targets])

    def residuals(self, Z: np.ndarray) -> np.ndarray:
        """Normalised terminal residuals (B, n_cond); NaN rows for failed rollouts."""
        fit = self.fitness
        P, T = fit.encoding.decode(Z)
        rep, _, _ = fit.rollout.evaluate(P, T)
        fit.n_repair_rollouts += len(Z)
        vals = np.stack([rep[q][:, -1] - v for q, v in self.targets.items()], axis=1)
        return vals / self.eps

    def _do(self, problem, X, **kwargs):
        if not self.targets or len(X) == 0:
            return X
        lo, hi = problem.xl, problem.xu
        Z = np.clip(np.asarray(X, dtype=float), lo, hi)
        B, n = Z.shape
        h = self.rel_step * (hi - lo)
        # forward differences (stepping inwards at the upper bound), at every candidate or, when
        # shared, at the first one only
        Zj = Z[:1] if self.shared else Z
        Bj = len(Zj)
        H = np.where(Zj + h <= hi, h, -h)
        pert = np.repeat(Zj[:, None, :], n, axis=1) + np.eye(n)[None, :, :] * H[:, None, :]
        R_all = self.residuals(np.vstack([Z, pert.reshape(Bj * n, n)]))
        r = R_all[:B]
        J = ((R_all[B:].reshape(Bj, n, -1) - r[:Bj, None, :]) / H[:, :, None]).transpose(0, 2, 1)  # (Bj, m, n)
        if self.shared:
            J = np.repeat(J, B, axis=0)
        if self.fitness.encoding.free_T:  # the GA chooses T; the repair moves the torque genes only
            J[:, :, -1] = 0.0
        for _ in range(self.n_iter):
            ok = np.all(np.isfinite(r), axis=1) & np.all(np.isfinite(J), axis=(1, 2))
            if not ok.any():
                break
            step = np.zeros_like(Z)
            step[ok] = -np.einsum("bnm,bm->bn", np.linalg.pinv(J[ok]), r[ok])
            Znew = np.clip(Z + step, lo, hi)
            rnew = self.residuals(Znew)
            better = np.nan_to_num(np.abs(rnew).max(axis=1), nan=np.inf) < np.nan_to_num(
                np.abs(r).max(axis=1), nan=np.inf
            )
            Z = np.where(better[:, None], Znew, Z)
            r = np.where(better[:, None], rnew, r)
        return Z

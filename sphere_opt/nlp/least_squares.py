"""Shooting as penalised bounded nonlinear least squares (the ``least_squares`` method).

For objectives that are a sum of squares on the grid (the RMS path error, the effort; see
:meth:`ShootingNLP._squares`) the single-shooting NLP over the genes z is solved as

    min_z  ||r(z)||^2 + ||rho v(z)||^2   within the gene box,

r the objective's residuals, v(z) the violation of every constraint row g of the NLP
(``max(0, g - ub) + min(0, g - lb)``: zero when g is within its bounds, equality rows
included), with scipy's trust-region-reflective ``least_squares`` and the exact Jacobian through
the RK4 rollout (CasADi forward mode, one rollout with sensitivities per Jacobian). Gauss-Newton
uses the residuals' structure: its model J^T J is the curvature L-BFGS has to learn, which over
a 30 s open-loop motion it does not (on circle_3p5, IPOPT with L-BFGS from a spline with 0.41 %
largest error raised the RMS error from 0.006 m to 1.3 m in 16 iterations, measured).
The penalty rho starts at ``rho0`` and is multiplied by 10, warm-starting from the last
solution, until the largest violation is within ``viol_tol`` (at most ``rounds`` rounds; near
a solution the violation falls ~10x a round, measured). With ``compiled`` (RK4) the residual and
its Jacobian run as native code (compiled once, cached).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..core import interrupts
from .shooting import ShootingNLP, compiled_functions

DIVERGED = 1e10  # a residual's stand-in where a trial step's rollout diverges (inf or NaN)

STATUS = {
    -1: "Least_Squares_Failed",
    0: "Maximum_Evaluations_Exceeded",
    1: "Least_Squares_Converged",
    2: "Least_Squares_Converged",
    3: "Least_Squares_Converged",
    4: "Least_Squares_Converged",
}


class PenalisedLeastSquares:
    """The residual r(z, rho) (n_r,) and its Jacobian (n_r, n_z) of one single-shooting NLP."""

    def __init__(self, nlp: ShootingNLP):
        if nlp.squares_fn is None:
            raise ValueError(
                "method least_squares needs an objective that is one sum of squares "
                "(path_error with path_measure rms, or effort)"
            )
        if nlp.M != 1:
            raise ValueError("method least_squares is single shooting: set segments: 1")
        self.nlp = nlp
        z, rho = ca.MX.sym("z", nlp.n_z), ca.MX.sym("rho")
        w = ca.vertcat(z, ca.MX(nlp.n_w - nlp.n_z, 1))
        squares, g = nlp.squares_fn(w)
        v = ca.fmax(g - nlp.ubg, 0) + ca.fmin(g - nlp.lbg, 0)
        r = ca.vertcat(squares, rho * v)
        self.r_fn = ca.Function("residuals", [z, rho], [r, v], ["z", "rho"], ["r", "violation"])
        self.j_fn = ca.Function("residual_jacobian", [z, rho], [ca.jacobian(r, z)], ["z", "rho"], ["J"])
        self.compiled = False
        if nlp.settings.compiled and nlp.settings.integrator == "rk4":
            fns = compiled_functions([self.r_fn, self.j_fn])
            if fns is not None:
                self.r_fn, self.j_fn = fns
                self.compiled = True

    def solve(
        self,
        z0: np.ndarray,
        rho0: float = 1.0,
        rounds: int = 8,
        viol_tol: float = 1e-6,
        max_nfev: int = 300,
        tol: float = 1e-10,
    ) -> dict:
        """From genes z0: {z, status, violation (largest, in the rows' units), nfev, njev,
        rounds, penalty}; ``max_nfev`` residual evaluations in all (the rounds share them, so a
        start's cost is bounded), ``tol`` scipy's ftol = xtol = gtol. The status
        is the last round's (``Maximum_Evaluations_Exceeded`` when it stopped at max_nfev)
        once the violation is within ``viol_tol``, else ``Infeasible_Penalty_Solution``;
        ``Invalid_Number_Detected`` when the rollout of z0 is not finite; ``interrupted`` on
        SIGINT/SIGTERM (checked before every evaluation, :mod:`sphere_opt.core.interrupts`), with
        z the point of least penalised cost evaluated in the round it came in."""
        with interrupts.handled(), interrupts.phase("least_squares"):
            return self._solve(z0, rho0, rounds, viol_tol, max_nfev, tol)

    def _solve(self, z0, rho0, rounds, viol_tol, max_nfev, tol) -> dict:
        from scipy.optimize import least_squares  # on first use: a problem file's validation does without scipy

        nlp = self.nlp
        z = np.clip(np.asarray(z0, dtype=float), nlp.enc.lower, nlp.enc.upper)
        nfev = njev = 0
        rho, status, viol = rho0, -1, np.inf
        if not np.all(np.isfinite(np.asarray(self.r_fn(z, rho)[0]))):  # the rollout of z0 diverges
            return {
                "z": z,
                "status": "Invalid_Number_Detected",
                "violation": viol,
                "nfev": 1,
                "njev": 0,
                "rounds": 0,
                "penalty": rho,
            }
        best = [np.inf, z]  # the round's least cost so far and its point
        calls = [0, 0]  # residual and Jacobian evaluations

        def residuals(zz):
            interrupts.checkpoint()
            calls[0] += 1
            r = np.asarray(self.r_fn(zz, rho)[0]).ravel()
            # a rollout that diverges on a trial step: a residual worse than any finite one, so that
            # the trust region shrinks back (scipy refuses non-finite residuals outright)
            r = np.where(np.isfinite(r), np.clip(r, -DIVERGED, DIVERGED), DIVERGED)
            cost = float(r @ r)
            if cost < best[0]:
                best[:] = [cost, np.array(zz)]
            return r

        def jacobian(zz):
            interrupts.checkpoint()
            calls[1] += 1
            J = np.nan_to_num(np.asarray(self.j_fn(zz, rho)), nan=0.0, posinf=0.0, neginf=0.0)
            return np.clip(J, -DIVERGED, DIVERGED)  # finite squares: scipy's x_scale="jac" sums J**2

        for k in range(rounds):
            best[0] = np.inf
            try:
                fit = least_squares(
                    residuals,
                    z,
                    jac=jacobian,
                    bounds=(nlp.enc.lower, nlp.enc.upper),
                    method="trf",
                    x_scale="jac",
                    ftol=tol,
                    xtol=tol,
                    gtol=tol,
                    max_nfev=max_nfev - nfev,
                )
            except KeyboardInterrupt:
                z = best[1] if np.isfinite(best[0]) else z
                viol = float(np.max(np.abs(np.asarray(self.r_fn(z, rho)[1])), initial=0.0))
                return {
                    "z": z,
                    "status": "interrupted",
                    "violation": viol,
                    "nfev": calls[0],
                    "njev": calls[1],
                    "rounds": k + 1,
                    "penalty": rho,
                }
            nfev, njev = nfev + fit.nfev, njev + fit.njev
            if np.all(np.isfinite(fit.fun)):
                z, status = fit.x, fit.status
            viol = float(np.max(np.abs(np.asarray(self.r_fn(z, rho)[1])), initial=0.0))
            if viol <= viol_tol or status < 0 or nfev >= max_nfev:
                break
            if k < rounds - 1:
                rho *= 10.0
        return {
            "z": z,
            "status": STATUS[status] if viol <= viol_tol else "Infeasible_Penalty_Solution",
            "violation": viol,
            "nfev": nfev,
            "njev": njev,
            "rounds": k + 1,
            "penalty": rho,
        }

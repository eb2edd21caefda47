"""fatrop on the collocation NLP: an interior-point method whose linear algebra is a Riccati
recursion over the stages (Vanroye et al., IROS 2023), shipped in CasADi's wheel.

:class:`FatropSolver` is :class:`~.collocation.IpoptSolver`'s counterpart: the same NLP, the same
derivatives (assembled from the terms, compiled or not), seen in the stage order of
``nlp.stages`` (``nlpsol: fatrop``, with CasADi's manual structure: nx, nu, ng per stage). Its
:attr:`solver` takes and returns the NLP's own order, so callers see no difference. fatrop wants
the full symmetric Hessian with the Lagrangian's gradient beside it, and the gradient of f
first: small MX wrappers around the assembled functions give those.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from .collocation import IpoptSolver, transcribe
from .iterations import IpoptIterations
from .stages import StageLayout, stage_layout
from .structure import Structure

# the models on which nlpsol auto runs fatrop, by measurement (benchmarks/fatrop.json, docs/log.md):
# on the planar ones it reached IPOPT's optima; on the full model its monotone barrier (its only
# one) took IPOPT-monotone's path: more iterations, a worse local optimum on circle_3p5_timed
AUTO_MODELS = ("planar_small_angle", "planar_exact")


class NotStageable(ValueError):
    """The NLP has no stage order (``nlp.stages``): fatrop cannot take it; the message says why."""


def fatrop_options(ipopt: dict) -> dict:
    """fatrop's options from the collocation solver's IPOPT ones that fatrop has (CasADi 3.8.2's
    build refuses acceptable_tol): the tolerance, the iteration limit and how far the start is
    pushed inside its bounds (IPOPT's fixed 1e-2, ``collocation_options``). Not mu_init: a file
    sets it for IPOPT's primal-dual warm start, which fatrop does not have (it starts cold)."""
    out: dict[str, Any] = {"print_level": 0}
    for k in ("tol", "max_iter", "bound_push", "bound_frac"):
        if k in ipopt:
            out[k] = ipopt[k]
    return out


class InStageOrder:
    """A fatrop nlpsol called with (and returning) the NLP's own variable and row order: the
    callable the collocation solver calls as it calls IPOPT's, with IPOPT's status names."""

    def __init__(self, solver: ca.Function, layout: StageLayout, max_iter: int):
        self.fn, self.lay, self.max_iter = solver, layout, max_iter
        self._pos, self._rpos = layout.position, layout.row_position

    def __call__(self, **kw) -> dict[str, Any]:
        lay, args = self.lay, dict[str, Any]()
        nv, ng = lay.perm.size, lay.rows.size
        for k in ("x0", "lbx", "ubx", "lam_x0"):
            if k in kw:
                args[k] = np.broadcast_to(np.asarray(kw[k], dtype=float).ravel(), (nv,))[lay.perm]
        lbg = np.broadcast_to(np.asarray(kw.get("lbg", -np.inf), dtype=float).ravel(), (ng,))[lay.rows]
        ubg = np.broadcast_to(np.asarray(kw.get("ubg", np.inf), dtype=float).ravel(), (ng,))[lay.rows]
        flip = lay.sign < 0
        args["lbg"], args["ubg"] = np.where(flip, -ubg, lbg), np.where(flip, -lbg, ubg)
        if "lam_g0" in kw:
            args["lam_g0"] = lay.sign * np.broadcast_to(np.asarray(kw["lam_g0"], dtype=float).ravel(), (ng,))[lay.rows]
        if "p" in kw:
            args["p"] = kw["p"]
        out = self.fn(**args)
        x, lam_x = (np.asarray(out[k]).ravel()[self._pos] for k in ("x", "lam_x"))
        g, lam_g = ((lay.sign * np.asarray(out[k]).ravel())[self._rpos] for k in ("g", "lam_g"))
        return {"x": x, "f": out["f"], "g": g, "lam_x": lam_x, "lam_g": lam_g, "lam_p": out["lam_p"]}

    def stats(self) -> dict:
        ist = dict(self.fn.stats())
        ist["fatrop_return_status"] = ist.get("return_status")
        if ist.get("success"):
            ist["return_status"] = "Solve_Succeeded"
        elif int(ist.get("iter_count", 0)) >= self.max_iter:
            ist["return_status"] = "Maximum_Iterations_Exceeded"
        else:  # fatrop's own (e.g. a failed restoration): not IPOPT's success names
            ist["return_status"] = f"fatrop_{ist.get('return_status', 'failed')}"
        return ist


class FatropSolver(IpoptSolver):
    """fatrop on the NLP of a structure (module docstring); raises :class:`NotStageable` when
    the NLP has no stage order or the build gives no derivative functions (``expand``, ``mx``).
    No warm start from a primal-dual point and no iteration callback: an interrupt stops it only
    when it returns."""

    layout: StageLayout

    def __init__(self, st: Structure, model, spec, ipopt: dict, build: str, progress: bool = False):
        if build in ("expand", "mx"):
            raise NotStageable(f"fatrop needs the assembled derivatives (build local, codegen or auto), not {build}")
        self.tr = tr = transcribe(st, model, spec)
        layout = stage_layout(tr)
        if isinstance(layout, str):
            raise NotStageable(layout)
        self.layout = layout
        self.iterations = IpoptIterations(tr.nv, tr.ng, tr.np)
        self._args = (ipopt, build, progress)
        self.eval_time = 0.0
        self._make()

    @property
    def can_warm_start(self) -> bool:
        return False

    def warm_solver(self) -> ca.Function | None:
        return None

    def _with_derivatives(self, fns: dict[str, ca.Function], opts: dict[str, Any]) -> None:
        tr, lay = self.tr, self.layout
        perm, rows = lay.perm.tolist(), lay.rows.tolist()
        S = ca.DM(ca.Sparsity.diag(tr.ng), lay.sign)
        Vs, P = ca.MX.sym("V", tr.nv), ca.MX.sym("P", tr.np)
        V = Vs[lay.position.tolist()]
        f, g = tr.functions["nlp"](V, P)
        nlp = ca.Function("nlp", [Vs, P], [f, ca.mtimes(S, g[rows])], ["x", "p"], ["f", "g"])
        f, grad = fns["grad_f"](V, P)
        grad_s = grad[perm]
        grad_f = ca.Function("nlp_grad_f", [Vs, P], [grad_s], ["x", "p"], ["grad_f_x"])
        g, J = fns["jac_g"](V, P)
        Js = ca.mtimes(S, J[rows, perm])
        jac_g = ca.Function("nlp_jac_g", [Vs, P], [ca.mtimes(S, g[rows]), Js], ["x", "p"], ["g", "jac_g_x"])
        lam_f, lam_s = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", tr.ng)
        lam_g = ca.mtimes(S, lam_s)[lay.row_position.tolist()]
        H = ca.triu2symm(fns["hess_lag"](V, P, lam_f, lam_g))[perm, perm]
        hess = ca.Function(
            "nlp_hess_l",
            [Vs, P, lam_f, lam_s],
            [lam_f * grad_s + ca.mtimes(Js.T, lam_s), H],
            ["x", "p", "lam_f", "lam_g"],
            ["grad_gamma_x", "hess_gamma_x_x"],
        )
        ipopt = self._args[0]
        fopts: dict[str, Any] = {
            "print_time": False,
            "error_on_fail": False,
            "calc_lam_p": False,
            "structure_detection": "manual",
            "N": lay.N,
            "nx": list(lay.nx),
            "nu": list(lay.nu),
            "ng": list(lay.ng),
            "fatrop": fatrop_options(ipopt),
            "cache": {"nlp_grad_f": grad_f, "nlp_jac_g": jac_g, "nlp_hess_l": hess},  # by name, as fatrop calls them
        }
        self.solver = InStageOrder(
            ca.nlpsol("collocation", "fatrop", nlp, fopts), lay, int(ipopt.get("max_iter", 3000))
        )  # type: ignore[assignment]
        self._restart = None

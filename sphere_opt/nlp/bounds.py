"""The bounds of one solve: variable and constraint bounds of a built :class:`Transcription`.

Everything numeric about a problem lands here (initial state, horizon, torque and slew bounds,
angle and power caps, boundary values, path tolerance and join time, lap count), so a
transcription is reused as long as the problem's structure is unchanged. The constraint rows'
bounds come from the problem's constraint objects (``sphere_opt.core.constraints``), found by the
name of the constraint each block belongs to.
"""
from __future__ import annotations

import numpy as np

from ..core.constraints import BoundsContext, by_name, problem_constraints
from ..core.problem import Problem
from .collocation import Transcription
from .points import signed_error

INF = np.inf


def variable_bounds(tr: Transcription, problem: Problem, sz, sw, sT: float) -> tuple[np.ndarray, np.ndarray]:
    """(lbx, ubx) in scaled variables: the torque bound (and slew limit) on the controls or the
    torque states, the initial state, the horizon; epigraph and slack variables are >= 0."""
    st, nx, N = tr.st, tr.nx, tr.st.N
    cons = by_name(problem_constraints(problem))
    h = problem.horizon
    lo, hi = cons["tau"].lo, cons["tau"].hi
    zl = np.full((tr.nz, 1), -INF)
    zu = np.full((tr.nz, 1), INF)
    if st.continuous:
        rate = cons["tau_rate"].rate
        zl[nx:, 0], zu[nx:, 0] = lo / sz[nx:], hi / sz[nx:]
        wl, wu = -rate / sw, rate / sw
    else:
        wl, wu = lo / sw, hi / sw
    Zkl = np.tile(zl, (1, tr.mesh_vars))
    Zku = np.tile(zu, (1, tr.mesh_vars))
    x0 = problem.model.normalize_state(np.asarray(problem.x0, dtype=float))
    Zkl[:nx, 0] = Zku[:nx, 0] = x0 / sz[:nx]
    Tl, Tu = (h.T_min, h.T_max) if h.free else (0.0, 0.0)  # a fixed T is a parameter
    parts_l = dict(Zk=Zkl, Zc=np.tile(zl, (1, N * tr.st.degree)), W=np.tile(np.reshape(wl, (-1, 1)), (1, N)),
                   T=Tl / sT)
    parts_u = dict(Zk=Zku, Zc=np.tile(zu, (1, N * tr.st.degree)), W=np.tile(np.reshape(wu, (-1, 1)), (1, N)),
                   T=Tu / sT)
    for part in [tr.peak_part(t) for t in tr.peak_terms] + [tr.slack_part(t) for t in tr.slack_terms]:
        parts_l[part], parts_u[part] = 0.0, INF
    return tr.pack(**parts_l), tr.pack(**parts_u)


def constraint_bounds(tr: Transcription, problem: Problem, T: float,
                      angles: dict[str, tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    """(lbg, ubg), block by block. ``T`` is used only for the join-time mask of the path
    tolerance (the guess of T when the horizon is free); ``angles`` are the angle bounds in
    force (``structure.effective_angles``)."""
    cons = by_name(problem_constraints(problem, angles))
    ctx = BoundsContext(problem, tr.layout.point_t * T, signed_error(problem.path))
    lbg, ubg = np.zeros(tr.ng), np.zeros(tr.ng)
    for blk in tr.blocks:
        s = slice(blk.start, blk.start + blk.n)
        lo, hi = (blk.lo, blk.hi) if blk.owner is None else cons[blk.owner.name].nlp_bounds(ctx)[blk.part]
        lbg[s], ubg[s] = lo, hi
    return lbg, ubg

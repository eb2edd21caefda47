"""Which constraint groups make a collocation NLP infeasible: feasibility-check solves.

When IPOPT reports an infeasible problem, the point it stops at (the end of its restoration
phase) spreads the violation over whatever rows are cheapest to violate, usually the dynamics
of some interval, which says nothing about the cause. :func:`diagnose` asks instead, for each
group of the problem's own constraints (terminal conditions, initial conditions, torque bounds,
torque slew limit, power caps, angle bounds, path tolerance, swept angle, horizon bounds),
whether the NLP becomes feasible with that group removed: a pure feasibility solve (all
objective weights zero) on the same built NLP, with that group's bounds set to infinity and a
budget of :data:`ITERATIONS` IPOPT iterations, from the robot at rest and then from the solve's
own starting point (IPOPT's infeasibility verdicts are local: from one start it may call a
feasible problem infeasible). The groups whose removal alone restores feasibility are the ones
that cannot be met together with the rest.
"""

from __future__ import annotations

import numpy as np

from ..core import interrupts
from ..core.constraints import AngleBound
from ..core.problem import Problem
from ..core.stats import IPOPT_CONVERGED
from .collocation import Bounds, Transcription

ITERATIONS = 600
INFEASIBLE = ("Infeasible_Problem_Detected", "Restoration_Failed")


def groups(tr: Transcription, problem: Problem) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(label, variable indices, constraint rows) of each group of the problem's constraints
    present in the transcription ``tr``."""
    st = tr.st
    idx = {k: np.asarray(v, dtype=int) for k, v in st.unpack(np.arange(st.nv, dtype=float)).items()}
    none = np.zeros(0, dtype=int)
    b, nx = problem.bounds, st.nx

    def rows(pred):
        sel = [np.arange(b.start, b.start + b.n) for b in tr.blocks if b.owner is not None and pred(b.owner)]
        return np.concatenate(sel) if sel else none

    def conditions(at):
        return lambda c: c.kind == "boundary" and c.at == at

    def quantities(at):
        return ", ".join(blk.owner.quantity for blk in tr.blocks if blk.owner is not None and conditions(at)(blk.owner))

    out = [
        (f"the terminal conditions ({quantities('T')})", none, rows(conditions("T"))),
        (f"the initial conditions ({quantities('0')})", none, rows(conditions("0"))),
    ]
    tau = f"the torque bound [{b.tau[0]:g}, {b.tau[1]:g}] N m"
    if st.continuous:
        torque = np.concatenate([idx["Zk"][nx:].ravel(), idx["Zc"][nx:].ravel()])
        out += [(tau, torque, none), (f"the torque slew limit {b.tau_rate:g} N m/s", idx["W"].ravel(), none)]
    else:
        out.append((tau, idx["W"].ravel(), none))
    for name, label in (
        ("power", f"the power cap {b.power} W"),
        ("power_sum", f"the summed power cap {b.power_sum} W"),
        ("path_tolerance", "the path tolerance"),
        ("sweep", "the swept angle (laps)"),
    ):
        out.append((label, none, rows(lambda c, name=name: c.name == name)))
    out.append(("the angle bounds", none, rows(lambda c: isinstance(c, AngleBound))))
    if problem.horizon.free:
        h = problem.horizon
        out.append((f"the horizon bounds [{h.T_min:g}, {h.T_max:g}] s", idx["T"].ravel(), none))
    return [(label, xi, gi) for label, xi, gi in out if xi.size or gi.size]


def diagnose(solver, tr: Transcription, problem: Problem, starts, p_feas, bounds: Bounds) -> str:
    """One line naming the constraint groups whose removal alone makes the NLP feasible.

    Args:
        solver: IPOPT on ``tr`` (reused). tr: the built transcription. starts: starting points
            (nv,), tried in turn. p_feas: NLP parameters with every objective weight zero.
            bounds: the solve's bounds.
    """
    culprits, checked = [], 0
    for label, xi, gi in groups(tr, problem):
        lx, ux, lg, ug = bounds.lbx.copy(), bounds.ubx.copy(), bounds.lbg.copy(), bounds.ubg.copy()
        lx[xi], ux[xi], lg[gi], ug[gi] = -np.inf, np.inf, -np.inf, np.inf
        checked += 1
        for v0 in starts:
            _, interrupted = interrupts.call_ipopt(
                solver, ITERATIONS, x0=np.clip(v0, lx, ux), p=p_feas, lbx=lx, ubx=ux, lbg=lg, ubg=ug
            )
            if interrupted:
                return "the feasibility checks were interrupted"
            if str(solver.stats().get("return_status")) in IPOPT_CONVERGED:
                culprits.append(label)
                break
    if not culprits:
        return (
            f"no single constraint group is to blame: the problem stays infeasible without any one of "
            f"the {checked} groups (feasibility checks of {ITERATIONS} iterations)"
        )
    if len(culprits) == 1:
        return f"{culprits[0]} cannot be met: without it the problem is feasible"
    return (
        f"{', '.join(culprits[:-1])} and {culprits[-1]} cannot all be met: without any one of them the "
        f"problem is feasible"
    )


def stall_advice(tr: Transcription, g, bounds: Bounds, T: float) -> str:
    """For a solve stopped as stalled at constraint values ``g`` (ng,) of horizon ``T`` [s]: the
    constraint groups still violated most there (:meth:`Transcription.worst_message`) and what to
    try, by the kind of the worst: the dynamics (the mesh or the guess cannot carry the motion)
    or a condition, bound or cap of the problem (it cannot be met from there)."""
    worst = tr.violations(g, bounds, T)
    where = tr.worst_message(g, bounds, T)
    if worst and worst[0][1].split(" ", 1)[0] in ("dynamics", "continuity"):
        hint = (
            "try more collocation.intervals, a guess that moves (--guess from a simulation or a coarser "
            "solve), or a small collocation.regularization"
        )
    else:
        hint = (
            "try a longer horizon or looser bounds; `sphere-opt validate` checks the conditions, and a "
            "solve with that group removed shows whether it is the one that cannot be met"
        )
    return f"{where}; {hint}"

"""The shell's attitude: the body axes drawn along the ground path (top view), and the geodesic
angle to the terminal attitude against time (a problem with one)."""

from __future__ import annotations

import numpy as np

from ...core.attitude import QUAT_NAMES, geodesic_angle
from ...models.rotations import quat_matrix_np
from . import style
from .motion import curves
from .style import label, title

AXIS_COLOURS = ("#d62728", "#2ca02c", "#1f3fbf")  # body x, y, z (as the animation)
N_GLYPHS = 9  # instants at which the body axes are drawn


def attitude_figure(result):
    """Top: the ground path with the shell's body axes (projected on the ground, length Rs) at
    evenly spaced instants, and the terminal attitude's axes dashed at the end. Bottom: the
    geodesic angle [rad] to the terminal attitude (plan and replay), or the angle turned from the
    start without one. None for a model without an attitude quaternion."""
    if not all(n in result.problem.model.report_names for n in QUAT_NAMES):
        return None
    plt = style.plt()
    prob = result.problem
    Rs = prob.model.params.Rs
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 8.0), gridspec_kw={"height_ratios": [3, 2]})
    rep = result.best.report
    Q = np.vstack([rep[n] for n in QUAT_NAMES])
    top.plot(rep["x"], rep["y"], color="0.6", lw=1.2, zorder=1)
    for i in np.linspace(0, Q.shape[1] - 1, N_GLYPHS).round().astype(int):
        R = quat_matrix_np(Q[:, i])
        for k, colour in enumerate(AXIS_COLOURS):
            top.plot([rep["x"][i], rep["x"][i] + Rs * R[0, k]], [rep["y"][i], rep["y"][i] + Rs * R[1, k]], color=colour)
    if prob.terminal_attitude is not None and "x" in prob.terminal and "y" in prob.terminal:
        R, xT, yT = quat_matrix_np(prob.terminal_attitude), prob.terminal["x"], prob.terminal["y"]
        for k, colour in enumerate(AXIS_COLOURS):
            top.plot([xT, xT + Rs * R[0, k]], [yT, yT + Rs * R[1, k]], color=colour, ls=(0, (3, 2)), lw=2.4, alpha=0.6)
    for k, name in enumerate(("body x", "body y", "body z")):
        top.plot([], [], color=AXIS_COLOURS[k], label=name)
    if prob.terminal_attitude is not None:
        top.plot([], [], color="0.3", ls=(0, (3, 2)), lw=2.4, label="target (dashed)")
    top.set(xlabel=label("x"), ylabel=label("y"), title=title(result, "shell attitude: body axes on the ground"))
    top.set_aspect("equal", adjustable="datalim")
    top.legend(loc="best", fontsize=7)
    target = prob.terminal_attitude if prob.terminal_attitude is not None else Q[:, 0]
    for traj, st in curves(result):
        r = traj.report
        q = np.vstack([r[n] for n in QUAT_NAMES])
        bottom.plot(r["t"], geodesic_angle(np.asarray(target), q), **st)
    what = "geodesic angle to the terminal attitude" if prob.terminal_attitude is not None else "angle from the start"
    bottom.set(xlabel=label("t", "s"), ylabel=f"{what} [rad]")
    bottom.legend(loc="best", fontsize=7)
    fig.tight_layout()
    return fig

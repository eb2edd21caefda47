"""Naming what an NLP point violates: the worst constraint rows, block by block."""
from __future__ import annotations

import numpy as np

from .collocation import Transcription


def violations(tr: Transcription, g, lbg, ubg, T: float) -> list[tuple[float, str]]:
    """(violation, description) for every block with a violated row, worst first.

    Violations are in each block's own units (the dynamics and continuity rows in scaled state
    units); the description names the row: the interval and state for the dynamics, the time of
    a path point.
    """
    g = np.asarray(g, dtype=float).ravel()
    v = np.maximum(np.maximum(lbg - g, g - ubg), 0.0)
    out = []
    names = list(tr.model.state_names) + [f"{n}(state)" for n in tr.model.control_names][: tr.nz - tr.nx]
    t_con = tr.layout.point_t * T
    for b in tr.blocks:
        vb = v[b.start:b.start + b.n]
        if vb.size == 0 or not np.max(vb) > 0:
            continue
        i = int(np.argmax(vb))
        if b.name == "dynamics":
            per = tr.nz * tr.st.degree
            k, r = divmod(i, per)
            where = f" (interval {k}, {names[r % tr.nz]})"
        elif b.name == "continuity":
            k, r = divmod(i, tr.nz)
            where = f" (interval {k}, {names[r]})"
        elif b.per_point:
            where = f" (t = {t_con[i // b.per_point]:.3g} s)"
        else:
            where = ""
        out.append((float(vb[i]), f"{b.name}{where} by {vb[i]:.3g}"))
    return sorted(out, key=lambda z: -z[0])


def worst_message(tr: Transcription, g, lbg, ubg, T: float, n: int = 3, floor: float = 1e-6) -> str:
    """One line naming the ``n`` worst-violated constraint blocks (those violated by more than
    ``floor``, or else the worst one), or saying none is."""
    vs = violations(tr, g, lbg, ubg, T)
    if not vs:
        return "no constraint violated"
    shown = [d for v, d in vs[:n] if v > floor] or [vs[0][1]]
    return "worst violated: " + ", ".join(shown)

"""Overlays of several solvers' results on one problem (``compare``): torques, powers, speeds
and ground paths of every replay, each solver in its own colour, dash pattern and marker, drawn
widest first so that lines that coincide stay visible."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import style
from .style import label

if TYPE_CHECKING:
    from ...core.result import Result


def _pairs(entries) -> list[tuple[str, Result]]:
    """(label, result) pairs from (label, result) tuples or objects with .label and .result."""
    out = []
    for e in entries:
        lab, res = (e.label, e.result) if hasattr(e, "result") else e
        if res is not None:
            out.append((lab, res))
    return out


def overlay_signal_figure(entries, key: str):
    """One report quantity (``tau1``, ``power1``, ``v``, ...) of every result against time."""
    pairs = _pairs(entries)
    plt = style.plt()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for k, (lab, res) in enumerate(pairs):
        rep = res.best.report
        ok = "" if res.success else " (FAILED)"
        ax.plot(rep["t"], rep[key], label=f"{lab}{ok}", **style.overlay_style(k, len(pairs), rep["t"].size))
    prob = pairs[0][1].problem
    if key.startswith("tau"):
        style.hline_bounds(ax, *prob.bounds.tau, "torque bounds")
    if key.startswith("power") and prob.bounds.power is not None:
        style.hline_bounds(ax, -prob.bounds.power, prob.bounds.power, f"power cap ±{prob.bounds.power:g} W")
    term = prob.terminal_conditions()
    if key in term:
        ax.axhline(term[key], color="firebrick", ls=":", lw=0.9, label=f"target {style.symbol(key)}(T) = {term[key]:g}")
    unit = "m/s" if key == "v" else None
    on_line = len(prob.model.ground) == 1  # v is then a signed velocity
    what = ("centre velocity" if on_line else "centre speed") if key == "v" else style.symbol(key)
    ax.set(xlabel="t [s]", ylabel=label(key, unit), title=f"{prob.name}: {what}, every solver's replay")
    ax.legend(loc="best")
    return fig


def overlay_path_figure(entries):
    """Ground paths of every result with the desired path; None on a model that rolls along a
    line."""
    pairs = _pairs(entries)
    prob = pairs[0][1].problem
    if len(prob.model.ground) < 2:
        return None
    plt = style.plt()
    fig, ax = plt.subplots(figsize=(6.4, 6))
    if prob.path is not None:
        ax.plot(
            *prob.path.path.reference(np.linspace(0, 1, 600), 1.0),
            color="0.45",
            ls=(0, (5, 3)),
            lw=1.0,
            label="desired path",
            zorder=1,
        )
    for k, (lab, res) in enumerate(pairs):
        rep = res.best.report
        ok = "" if res.success else " (FAILED)"
        ax.plot(rep["x"], rep["y"], label=f"{lab}{ok}", **style.overlay_style(k, len(pairs), rep["t"].size))
    ax.set(xlabel=label("x"), ylabel=label("y"), title=f"{prob.name}: ground paths, every solver's replay")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    return fig


def overlay_figures(entries, out: Path, formats=("png",)) -> list[Path]:
    """Write overlay_<key>.<fmt> for the torques, powers and speed (and overlay_path for the
    full model) of every entry: (label, result) pairs, or objects with .label and .result
    (compare's entries); entries without a result are skipped. Returns the files written."""
    pairs = _pairs(entries)
    if not pairs:
        return []
    fmts = style.parse_formats(formats)
    keys = [k for m in pairs[0][1].problem.model.motors for k in (m.torque, m.power)] + ["v"]
    makers = [(f"overlay_{key}", lambda key=key: overlay_signal_figure(pairs, key)) for key in keys]
    return style.one_at_a_time([*makers, ("overlay_path", lambda: overlay_path_figure(pairs))], Path(out), fmts)

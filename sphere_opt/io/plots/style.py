"""Shared figure machinery: the lazily imported matplotlib (Agg), symbols and units of the
report quantities, titles, distinct line styles for overlays, bounds drawn as bands, and saving
in several formats."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

FORMATS = ("png", "pdf", "svg")
DPI = 150  # readable on screen and in print at the default figure sizes

# report name -> (symbol, unit) as in the paper: tau_i motor torques, lam, xi joint angles,
# alpha the planar pendulum angle, P_i motor powers
SYMBOLS = {
    "x": ("x", "m"),
    "y": ("y", "m"),
    "v": ("v", "m/s"),
    "vx": ("ẋ", "m/s"),
    "vy": ("ẏ", "m/s"),
    "tau1": ("τ₁", "N·m"),
    "tau2": ("τ₂", "N·m"),
    "power1": ("P₁", "W"),
    "power2": ("P₂", "W"),
    "lam": ("λ", "rad"),
    "xi": ("ξ", "rad"),
    "lam_dot": ("λ̇", "rad/s"),
    "xi_dot": ("ξ̇", "rad/s"),
    "alpha": ("α", "rad"),
    "alpha_dot": ("α̇", "rad/s"),
    "phi": ("φ", "rad"),
    "phi_dot": ("φ̇", "rad/s"),
    "theta": ("θ", "rad"),
    "psi": ("ψ", "rad"),
    "wx": ("$\\omega_x$", "rad/s"),
    "wy": ("$\\omega_y$", "rad/s"),
    "wz": ("$\\omega_z$", "rad/s"),
    "energy": ("E", "J"),
}


def plt():
    """matplotlib.pyplot on the Agg backend, imported on first use."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as pyplot

    pyplot.rcParams.update(
        {
            "font.size": 10,
            "axes.titlesize": 10,
            "legend.fontsize": 8,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "figure.dpi": 100,
        }
    )
    return pyplot


def symbol(name: str) -> str:
    return SYMBOLS.get(name, (name, ""))[0]


def label(name: str, unit: str | None = None) -> str:
    """Axis label 'symbol [unit]'."""
    sym, u = SYMBOLS.get(name, (name, ""))
    u = u if unit is None else unit
    return f"{sym} [{u}]" if u else sym


def verdict(result) -> str:
    """'ok (<status>)', or 'FAILED: <why>' (the replay's disagreement when that is why)."""
    if result.success:
        return f"ok ({result.status})"
    msg = result.message
    return "FAILED: " + (msg.split(", but ")[-1].split(":")[0] if ", but " in msg else result.status)


def title(result, what: str = "") -> str:
    """'<problem> · <solver> · <verdict>' over what the figure shows (wrapped)."""
    import textwrap

    head = f"{result.problem.name} · {result.solver} · {verdict(result)}"
    return "\n".join(textwrap.wrap(head, 90) + (textwrap.wrap(what, 90) if what else []))


def parse_formats(text: str | tuple | list | None) -> tuple[str, ...]:
    """'png,pdf' -> ('png', 'pdf'); raises ValueError naming the allowed formats."""
    if text is None:
        return ("png",)
    items = [f.strip().lower() for f in (text.split(",") if isinstance(text, str) else text) if f.strip()]
    bad = [f for f in items if f not in FORMATS]
    if bad or not items:
        raise ValueError(f"unknown figure format {bad[0] if bad else text!r}; choose from {','.join(FORMATS)}")
    return tuple(dict.fromkeys(items))


def one_at_a_time(figures, out: Path, formats=("png",), dpi: int = DPI) -> list[Path]:
    """Make and save ``figures``, (file stem, function of no arguments returning a Figure or
    None) pairs, in order, with SIGINT and SIGTERM acted on only between them: a KeyboardInterrupt
    raised inside matplotlib (in its font loading) can abort the process with a double free
    (matplotlib#21364; it once ended a CI run's save with exit -6). A signal during a figure is
    recorded, and raised as a KeyboardInterrupt before the next one, before each rendering
    (:func:`save`) and at the end (the ``figures`` phase of :mod:`sphere_opt.core.interrupts`, with
    its handler also for library use). Returns the files written."""
    from ...core import interrupts

    files = []
    with interrupts.handled(), interrupts.phase("figures"):
        for stem, make in figures:
            interrupts.checkpoint()
            fig = make()
            if fig is not None:
                files += save(fig, Path(out), stem, formats, dpi)
    return files


def save(fig, out: Path, stem: str, formats=("png",), dpi: int = DPI) -> list[Path]:
    """Write ``fig`` as out/stem.<fmt> for every format, each through a temporary file and a
    rename; closes the figure and returns the files. A signal recorded meanwhile (see
    :func:`one_at_a_time`) is acted on before each rendering."""
    from ...core.interrupts import checkpoint

    files = []
    try:
        fig.tight_layout()
        for fmt in formats:
            checkpoint()
            path = Path(out) / f"{stem}.{fmt}"
            # a name unique to this call: two plots of one folder at once must not write one file
            fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{stem}.", suffix=f".tmp.{fmt}")
            os.close(fd)
            try:
                fig.savefig(name, dpi=dpi, format=fmt)
                os.replace(name, path)
            except BaseException:
                Path(name).unlink(missing_ok=True)
                raise
            files.append(path)
    finally:
        plt().close(fig)
    return files


def hline_bounds(ax, lo: float | None, hi: float | None, what: str) -> None:
    """Draw the bounds lo and hi (either may be None) as dashed lines, labelled once."""
    lines = [v for v in (lo, hi) if v is not None and np.isfinite(v)]
    for k, v in enumerate(lines):
        ax.axhline(v, color="firebrick", lw=1.0, ls=(0, (4, 2)), label=what if k == 0 else None, zorder=1)


# distinct styles for overlays: colour, dash pattern, marker; drawn thick-first so coinciding lines
# stay visible (a later, thinner line runs inside an earlier, wider one; markers are staggered)
COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#17becf")
DASHES = ("-", (0, (6, 2)), (0, (2, 1.5)), (0, (6, 2, 1.5, 2)), (0, (1, 1)), (0, (8, 3, 2, 3, 2, 3)), "-")
MARKERS = ("o", "s", "^", "D", "v", "P", "X")


def overlay_style(k: int, n: int, n_points: int) -> dict:
    """Line style of the k-th of n overlaid lines with n_points samples."""
    every = max(1, n_points // 12)
    return dict(
        color=COLORS[k % len(COLORS)],
        ls=DASHES[k % len(DASHES)],
        lw=max(1.0, 3.2 - 2.2 * k / max(n - 1, 1)),
        marker=MARKERS[k % len(MARKERS)],
        ms=4,
        markevery=(int(k * every / max(n, 1)), every),
        zorder=2 + k,
    )


def plan_replay_style(which: str) -> dict:
    """The plan (the solver's own grid) as markers on a thin line, the replay as a solid line."""
    if which == "plan":
        return dict(color="0.2", ls="none", marker=".", ms=3, label="plan (solver grid)", zorder=3)
    return dict(color="#6baed6", lw=2.4, label="replay (CVODES)", zorder=2)

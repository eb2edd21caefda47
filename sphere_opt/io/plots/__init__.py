"""Figures of results, for a reader of a robotics paper: symbols (τ₁, λ, ξ, α, P₁) in labels,
titles naming problem, solver and status, bounds and targets drawn from the Problem, the plan
against its replay, the path error with its tolerance band, and overlays of several solvers.

matplotlib (Agg backend) is imported only when a figure is made. Each figure function takes a
:class:`~sphere_opt.io.result.Result` and returns a matplotlib Figure, or None where it does not
apply (no path, no replay, no GA history); :func:`save_figures` writes them all.
"""

from __future__ import annotations

from pathlib import Path

from .attitude import attitude_figure
from .contact import contact_figure
from .motion import path_error_figure, path_figure, plan_replay_figure
from .overlay import overlay_figures, overlay_path_figure, overlay_signal_figure
from .signals import angles_figure, convergence_figure, powers_figure, torques_figure
from .style import DPI, FORMATS, one_at_a_time, parse_formats, save
from .style import plt as _plt  # noqa: F401  (scripts use it)

# file stem -> figure function, in the order they are written
FIGURES = {
    "path": path_figure,
    "path_error": path_error_figure,
    "plan_replay": plan_replay_figure,
    "angles": angles_figure,
    "torques": torques_figure,
    "powers": powers_figure,
    "convergence": convergence_figure,
    "contact": contact_figure,
    "attitude": attitude_figure,
}


def save_figures(result, out: str | Path, formats=("png",), dpi: int = DPI) -> list[Path]:
    """Write every figure that applies to ``result`` into ``out`` as <name>.<fmt> for each of
    ``formats`` (``png``, ``pdf``, ``svg``; a sequence or a comma-separated string) at ``dpi``;
    returns the files written."""
    return one_at_a_time(
        [(stem, lambda make=make: make(result)) for stem, make in FIGURES.items()],
        Path(out),
        parse_formats(formats),
        dpi,
    )


def _save(fig, path: str | Path) -> Path:
    """Save one figure to ``path`` (its suffix names the format); for scripts."""
    path = Path(path)
    return save(fig, path.parent, path.stem, (path.suffix.lstrip(".") or "png",))[0]


__all__ = [
    "FIGURES",
    "FORMATS",
    "save_figures",
    "overlay_figures",
    "path_figure",
    "path_error_figure",
    "plan_replay_figure",
    "angles_figure",
    "torques_figure",
    "powers_figure",
    "convergence_figure",
    "attitude_figure",
    "overlay_signal_figure",
    "overlay_path_figure",
    "parse_formats",
]

"""The ``crosscheck`` command, and the ``--crosscheck`` step of ``solve`` and ``compare``."""

from __future__ import annotations

from pathlib import Path

from .figures import overlay_figures

LINES = (
    "path_diff_max",
    "path_diff_final",
    "lam_diff_max",
    "xi_diff_max",
    "energy_work_residual_mujoco",
    "energy_work_residual_result",
    "slip_max",
    "normal_force_diff_max",
    "tangential_force_diff_max",
    "friction_required_result",
    "friction_required_mujoco",
    "attitude_diff_max",
    "attitude_diff_final",
    "attitude_error_mujoco",
    "position_error_mujoco",
)
UNITS = {
    "attitude_diff_max": "rad",
    "attitude_diff_final": "rad",
    "attitude_error_mujoco": "rad",
    "position_error_mujoco": "m",
    "path_diff_max": "m",
    "path_diff_final": "m",
    "lam_diff_max": "rad",
    "xi_diff_max": "rad",
    "energy_work_residual_mujoco": "J",
    "energy_work_residual_result": "J",
    "slip_max": "m/s",
    "normal_force_diff_max": "N",
    "tangential_force_diff_max": "N",
}


def crosscheck_folder(folder, tolerance: float | None = None, out: Path | None = None, figures: bool = True) -> dict:
    """Cross-check a result folder; writes crosscheck.json and the overlay figures into ``out``
    (default: the folder itself) and returns the summary."""
    from ...core.jsondata import strict_json
    from ...io.result import atomic_write
    from .check import crosscheck

    summary, res, run = crosscheck(folder, tolerance=tolerance)
    out = Path(out) if out is not None else res.path
    out.mkdir(parents=True, exist_ok=True)
    if figures:
        summary["figures"] = [p.name for p in overlay_figures(summary, res, run, out)]
    atomic_write(out / "crosscheck.json", strict_json(summary, indent=2))
    return summary


def summary_lines(summary: dict) -> list[str]:
    """The summary as aligned text lines, one figure a line."""
    head = f"MuJoCo cross-check of {summary['problem']} [{summary['solver']}] against the {summary['against']}"
    if summary["ok"] is not None:
        head += f": {'ok' if summary['ok'] else 'DISAGREES'} (tolerance {summary['tolerance']:g} m)"
    lines = [head]
    for k in LINES:
        v = summary.get(k)
        if v is not None:
            lines.append(f"  {k:28s} {v:.4g} {UNITS.get(k, '')}".rstrip())
    mj = summary["mujoco"]
    lines.append(f"  MuJoCo wall time {mj['wall_time_s']:.2f} s ({mj['wall_time_per_sim_s']:.3g} s per simulated s)")
    return lines


def markdown_section(summaries: dict[str, dict]) -> str:
    """A Markdown section for a comparison report: one row per solver, links to the figures."""
    cols = (
        "path_diff_max",
        "path_diff_final",
        "lam_diff_max",
        "xi_diff_max",
        "slip_max",
        "friction_required_result",
        "friction_required_mujoco",
    )
    lines = ["", "## MuJoCo cross-check", "", "| solver | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for label, s in summaries.items():
        lines.append(f"| {label} | " + " | ".join("—" if s.get(c) is None else f"{s[c]:.3g}" for c in cols) + " |")
    lines.append("")
    for label, s in summaries.items():
        lines += [f"![{label} {f}]({label}/{f})" for f in s.get("figures", [])]
    return "\n".join(lines) + "\n"

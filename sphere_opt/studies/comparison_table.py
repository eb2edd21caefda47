"""The comparison's table: its columns, its cells and its Markdown (``comparison.md``), from a
comparison as :func:`sphere_opt.studies.compare.run_compare` returns it (plain data)."""

from __future__ import annotations

from ..core.stats import IPOPT_CONVERGED

COLUMNS = (
    "solver",
    "status",
    "objective",
    "objective_replayed",
    "boundary_error",
    "constraint_violation",
    "build_s",
    "solve_s",
    "replay_s",
    "wall_time_s",
    "evaluations",
    "message",
)
# the paper's figures, by the key of a problem file's ``paper:`` section: (our metric of the
# same quantity, its unit); compare sets the paper's figure beside our replayed metric
PAPER_FIGURES = {
    "peak_power_ga": ("peak_power", "W"),
    "final_time_ga": ("final_time", "s"),
    "max_path_error_pct": ("max_path_error_pct", "%"),
    "peak_power1_after": ("peak_power1", "W"),
    "peak_power2_after": ("peak_power2", "W"),
}


def paper_figures(paper: dict) -> list[tuple[str, str, float]]:
    """(our metric, unit, the paper's figure) for every figure of a ``paper:`` section that has
    a metric of the same quantity (:data:`PAPER_FIGURES`)."""
    return [(*PAPER_FIGURES[k], float(v)) for k, v in paper.items() if k in PAPER_FIGURES]


def format_cell(v, flag: str = "") -> str:
    """A table cell: 4 significant digits, yes/no, or a dash for None; a number of a flagged
    run carries the run's footnote mark ``flag`` (e.g. ``†1``) in its own cell."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}" + (f" {flag}" if flag else "")
    if isinstance(v, int):
        return str(v) + (f" {flag}" if flag else "")
    return str(v)


def status_label(row: dict) -> str:
    """``ok`` for a run that succeeded, else its status; a solver status that reads like success
    (IPOPT's ``Solve_Succeeded`` on a run whose replay disagrees) becomes ``flagged``."""
    if row.get("success"):
        return "ok"
    status = row.get("status") or "flagged"
    return "flagged" if status in {"ok", "success", *IPOPT_CONVERGED} else status


def footnote_marks(rows: list[dict], start: int = 1) -> dict[str, str]:
    """A footnote mark per flagged (or not run) row, by solver label: ``†1``, ``†2``, ..."""
    flagged = [r["solver"] for r in rows if not r.get("success")]
    return {label: f"†{k}" for k, label in enumerate(flagged, start)}


def comparison_columns(comp: dict) -> list[str]:
    """:data:`COLUMNS`, with one column per paper figure after the objectives."""
    figs = [f"{metric} [{unit}] (paper {v:g})" for metric, unit, v in paper_figures(comp["paper"])]
    return list(COLUMNS[:4]) + figs + list(COLUMNS[4:])


def comparison_markdown(comp: dict) -> str:
    """A Markdown table of a comparison, one row per solver, every column of
    :func:`comparison_columns`; every number of a flagged run is marked, with a footnote that
    gives the reason."""
    cols = comparison_columns(comp)
    keys = list(COLUMNS[:4]) + [m for m, _, _ in paper_figures(comp["paper"])] + list(COLUMNS[4:])
    marks = footnote_marks(comp["rows"])
    lines = [f"# {comp['problem']} ({comp['model']})", "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in comp["rows"]:
        flag = marks.get(r["solver"], "")
        cells = [
            format_cell(r.get(k), flag) if k != "status" else status_label(r) + (f" {flag}" if flag else "")
            for k in keys
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [""] + [
        f"{mark} {label}: not a result, {next(r for r in comp['rows'] if r['solver'] == label)['message']}"
        for label, mark in marks.items()
    ]
    lines += [
        "",
        "Measured on the replay: the solver's controls integrated open loop by CVODES. Times: build_s is "
        "collocation's NLP build or the GA's compile and set-up, solve_s IPOPT or the GA's search, replay_s the "
        "final CVODES replay.",
        f"Paper: {comp['paper']}",
        "",
        "Choices:",
    ] + [f"- {c}" for c in comp["choices"]]
    return "\n".join(lines) + "\n"

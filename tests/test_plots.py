"""Figures: every figure function runs on a planar and a full result and draws what a reader
needs (symbols, the Problem's bounds and targets, problem, solver and status in the title);
formats; overlays keep coinciding solvers apart; the CLI's --format."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sphere_opt.core.result import Result
from sphere_opt.io import plots
from sphere_opt.io.config import build_problem, load_config, load_problem, solver_options
from sphere_opt.solvers import solve

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


@pytest.fixture(scope="module")
def planar():
    """straight_power solved by collocation on a coarse mesh (a plan and its replay)."""
    problem, cfg = load_problem(PROBLEMS / "straight_power.yaml")
    _, opts = solver_options(cfg, "collocation")
    return solve(problem, "collocation", opts.model_copy(update={"intervals": 20}), progress=False)


@pytest.fixture(scope="module")
def full():
    """A full-model result on the figure-eight problem, built by simulation: Fig. 4's torques for
    3 s as the 'plan', the same with tau2 lowered as its 'replay' (so they disagree), and a GA
    history; flagged as a replay disagreement."""
    cfg = load_config(PROBLEMS / "paper_fig4_forward.yaml").model_copy(update={"final_time": 3.0})
    sim = build_problem(cfg)
    plan = solve(sim, "simulate", progress=False).trajectory
    replay = solve(
        replace(sim, law_params=sim.law_params * np.array([1.0, 0.9])), "simulate", progress=False
    ).trajectory
    problem, _ = load_problem(PROBLEMS / "figure8.yaml")
    return Result(
        problem=problem,
        solver="collocation",
        status="replay_disagrees",
        solver_status="Solve_Succeeded",
        message="IPOPT: Solve_Succeeded in 9 iterations, but the CVODES replay disagrees with the NLP: "
        "objective off by 0.1",
        trajectory=plan,
        replay=replay,
        settings={"xi_guard": 1.3, "replay_path_tol": 0.02},
        history={"best": [3.0, 2.0, 1.5], "mean": [5.0, 4.0, 2.0]},
    )


def _texts(fig) -> str:
    out = [t.get_text() for t in fig.texts]
    for ax in fig.axes:
        out += [ax.get_title(), ax.get_xlabel(), ax.get_ylabel()] + [t.get_text() for t in ax.texts]
        leg = ax.get_legend()
        if leg is not None:
            out += [t.get_text() for t in leg.get_texts()]
    return "\n".join(out)


def _hlines(fig) -> set[float]:
    """y values of horizontal lines across every axis."""
    ys = set()
    for ax in fig.axes:
        for ln in ax.get_lines():
            y = np.asarray(ln.get_ydata(), dtype=float)
            if y.size == 2 and y[0] == y[1]:
                ys.add(round(float(y[0]), 9))
    return ys


@pytest.mark.parametrize("name", list(plots.FIGURES))
@pytest.mark.parametrize("which", ["planar", "full"])
def test_every_figure_function_runs(name, which, request):
    res = request.getfixturevalue(which)
    fig = plots.FIGURES[name](res)
    applies = which == "full" or name not in ("path_error", "convergence", "attitude")  # planar: no path, GA, attitude
    assert (fig is not None) == applies
    if fig is None:
        return
    text = _texts(fig)
    assert res.problem.name in text and "collocation" in text
    assert ("ok" in text) if res.success else ("FAILED: the CVODES replay disagrees with the NLP" in text)
    for code in ("tau1", "power1", "lam_dot", "alpha"):
        assert code not in text  # symbols, not code names
    plots.style.plt().close(fig)


def test_symbols_and_bounds(planar, full):
    fig = plots.torques_figure(planar)
    assert "τ₁" in _texts(fig) and {6.0, -6.0, 10.0, -10.0} <= _hlines(fig)  # ±6 N·m and the 10 N·m/s slew limit
    fig = plots.torques_figure(full)
    assert "τ₁" in _texts(fig) and "τ₂" in _texts(fig) and {6.0, -6.0} <= _hlines(fig)
    fig = plots.angles_figure(planar)
    assert "α" in _texts(fig) and "λ̇" in _texts(fig)
    # alpha on its own axis: its panel's range is the pendulum's swing, not the shell's winding
    assert np.ptp(fig.axes[0].get_ylim()) < 2.0
    fig = plots.angles_figure(full)
    assert "ξ" in _texts(fig) and {1.3, -1.3} <= _hlines(fig)
    fig = plots.powers_figure(planar)
    assert "P₁" in _texts(fig) and "peak |P₁|" in _texts(fig)
    fig = plots.path_figure(planar)  # the line's targets, from the Problem: X = 5 m, 1.5 m/s at T = 7 s
    assert "target x(T) = 5 m" in _texts(fig) and "target v(T) = 1.5 m/s" in _texts(fig)


def test_power_cap_and_tolerance_band_come_from_the_problem(planar, full):
    capped = replace(planar, problem=replace(planar.problem, bounds=replace(planar.problem.bounds, power=6.604)))
    assert {6.604, -6.604} <= _hlines(plots.powers_figure(capped))
    spec = replace(full.problem.path, tolerance=0.05, join_time=1.0)
    fig = plots.path_error_figure(replace(full, problem=replace(full.problem, path=spec)))
    assert "tolerance 0.05 m from t = 1 s" in _texts(fig)
    assert "along-track" in _texts(fig) and "cross-track" in _texts(fig)


def test_plan_against_replay_shows_the_gap(full):
    fig = plots.plan_replay_figure(full)
    gap = fig.axes[2].get_lines()[0].get_ydata()
    assert np.max(gap) > 1e-3  # the two simulations differ, and the figure shows it
    assert "objective: plan" in _texts(fig)
    assert not _hlines(fig)  # the path-error tolerance is no threshold on the position gap


def test_plan_against_replay_states_the_path_error_check(full):
    """On a path, the figure states the check the solver makes: the largest path errors of plan and
    replay and the tolerance they must agree within, and plots their path errors' difference."""
    fig = plots.plan_replay_figure(full)
    e_plan, e_rep = full.metrics["max_path_error"], full.replay_metrics["max_path_error"]
    assert e_plan != e_rep
    assert f"largest path error: plan {e_plan:.4g} m, replay {e_rep:.4g} m (to agree within 0.02 m)" in _texts(fig)
    diff = next(ln for ln in fig.axes[2].get_lines() if ln.get_label() == "|path error: plan − replay|")
    assert np.max(diff.get_ydata()) >= abs(e_plan - e_rep) - 1e-3  # it bounds the checked difference


def test_save_figures_in_every_format(planar, tmp_path):
    files = plots.save_figures(planar, tmp_path, formats="png,pdf,svg")
    stems = {f.stem for f in files}
    assert {"path", "angles", "torques", "powers", "plan_replay"} <= stems
    for stem in stems:
        for fmt in ("png", "pdf", "svg"):
            assert (tmp_path / f"{stem}.{fmt}").stat().st_size > 1000
    assert not list(tmp_path.glob(".*"))  # no temporary files left
    from PIL import Image

    w, h = Image.open(tmp_path / "torques.png").size
    assert w >= 900 and h >= 500  # readable at the default resolution
    with pytest.raises(ValueError, match="png,pdf,svg"):
        plots.parse_formats("png,jpg")


def test_overlays_keep_coinciding_lines_apart(planar, tmp_path):
    files = plots.overlay_figures([("ga_paper", planar), ("collocation", planar), ("hybrid", planar)], tmp_path)
    assert {f.name for f in files} == {"overlay_tau1.png", "overlay_power1.png", "overlay_v.png"}
    fig = plots.overlay_signal_figure([("a", planar), ("b", planar), ("c", planar)], "tau1")
    lines = [ln for ln in fig.axes[0].get_lines() if ln.get_label()[:1] in ("a", "b", "c")]
    styles = {(ln.get_color(), str(ln.get_linestyle()), ln.get_marker(), ln.get_linewidth()) for ln in lines}
    assert len(styles) == 3  # the same data three times, three distinguishable styles
    widths = [ln.get_linewidth() for ln in lines]
    assert widths == sorted(widths, reverse=True)  # widest first, so later ones show inside


def test_overlays_on_the_full_model(full, tmp_path):
    files = plots.overlay_figures([("ga_paper", full), ("collocation", full)], tmp_path, formats=("svg",))
    assert {f.name for f in files} == {f"overlay_{k}.svg" for k in ("tau1", "tau2", "power1", "power2", "v", "path")}
    fig = plots.overlay_path_figure([("ga_paper", full), ("collocation", full)])
    assert "desired path" in _texts(fig) and "ga_paper (FAILED)" in _texts(fig)


def test_cli_format_flag(tmp_path, capsys):
    from sphere_opt.cli import main

    out = tmp_path / "o"
    assert (
        main(["solve", str(PROBLEMS / "paper_fig4_forward.yaml"), "--quiet", "--out", str(out), "--format", "pdf"]) == 0
    )
    assert (out / "path.pdf").exists() and (out / "path.png").exists()
    with pytest.raises(SystemExit) as exc:
        main(["solve", str(PROBLEMS / "paper_fig4_forward.yaml"), "--format", "bmp"])
    assert exc.value.code == 2 and "png,pdf,svg" in capsys.readouterr().err


def test_convergence_marks_an_infeasible_best_apart(full):
    """A best that violates a constraint (best_cv > 0) is drawn on its own grey dotted line, not
    as the feasible best: early generations' 'best' may be the robot at rest, off the task."""
    res = replace(
        full, history={"best": [0.0, 0.0, 2.0, 1.5], "best_cv": [3.0, 1.0, 0.0, 0.0], "mean": [5.0, 4.0, 3.0, 2.0]}
    )
    ax = plots.convergence_figure(res).axes[0]
    lines = {ln.get_label(): np.asarray(ln.get_ydata(), dtype=float) for ln in ax.get_lines()}
    assert np.array_equal(np.isnan(lines["best (feasible)"]), [True, True, False, False])
    assert np.array_equal(lines["best (infeasible)"][:2], [0.0, 0.0]) and np.isnan(lines["best (infeasible)"][2:]).all()
    only_feasible = plots.convergence_figure(full).axes[0]
    assert "best (infeasible)" not in {ln.get_label() for ln in only_feasible.get_lines()}


def test_plan_against_replay_of_a_run_without_an_objective(full):
    """A failed run whose objective is not a number (None in the metrics: a diverged rollout) still
    gets its figure, the objective shown as n/a (it raised a TypeError in a results-table run)."""
    broken = replace(full, metrics_override={"objective": None})
    assert "objective: plan n/a" in _texts(plots.plan_replay_figure(broken))

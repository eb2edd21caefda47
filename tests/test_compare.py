"""`compare` and the Pareto fronts of final time against peak power (issue: paper end to end)."""

from __future__ import annotations

import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from sphere_opt.core.dominance import non_dominated
from sphere_opt.studies.compare import comparison_columns, comparison_markdown, evaluations_to_within, run_compare
from sphere_opt.studies.pareto import collocation_front, hypervolume

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


def test_non_dominated_and_hypervolume():
    P = np.array([[1.0, 5.0], [2.0, 3.0], [3.0, 4.0], [4.0, 1.0]])
    assert non_dominated(P).tolist() == [True, True, False, True]
    # staircase area up to (5, 6): 1*1 + 1*3 (x in [1,2)) ... computed by hand
    hv = hypervolume(P[non_dominated(P)], [5.0, 6.0])
    assert abs(hv - (1 * 1 + 2 * 3 + 1 * 5)) < 1e-12  # strips [4,5)x[1,6), [2,4)x[3,6), [1,2)x[5,6)


def test_evaluations_to_within_counts_feasible_bests_only():
    """The first evaluation count at which a run's best feasible objective is within the
    fraction of the target; None when never, and None for a two-stage GA's history, which keeps
    no per-generation best of the objective compared."""
    run = {"best": [9.0, 5.2, 5.04, 5.0], "best_cv": [0.0, 0.1, 0.0, 0.0], "n_evals": [20, 40, 60, 80]}
    assert evaluations_to_within({"runs": [run]}, 5.0, 0.01) == 60  # 5.2 at 40 is infeasible
    assert evaluations_to_within({"runs": [run]}, 5.0, 0.05) == 60
    assert evaluations_to_within({"runs": [run]}, 4.0, 0.01) is None
    assert evaluations_to_within({"runs": [{"stage1": run}]}, 5.0, 0.05) is None


@pytest.mark.slow
def test_compare_straight_line_has_every_column(tmp_path):
    comp = run_compare(PROBLEMS / "straight_power.yaml", tmp_path, large={"pop_size": 20, "n_gen": 30, "n_runs": 1})
    labels = [r["solver"] for r in comp["rows"]]
    assert labels == ["polynomial", "ga_paper", "ga_large", "shooting", "collocation", "hybrid"]
    md = (tmp_path / "comparison.md").read_text()
    header = next(line for line in md.splitlines() if line.startswith("| solver"))
    assert [c.strip() for c in header.strip("|").split("|")] == comparison_columns(comp)
    assert "peak_power [W] (paper 6.11)" in comparison_columns(comp)
    assert len([line for line in md.splitlines() if line.startswith("| ")]) == 1 + len(labels)
    data = json.loads((tmp_path / "comparison.json").read_text())
    for r in data["rows"]:
        assert r["success"], r
        assert r["objective_replayed"] is not None and r["wall_time_s"] > 0
    col = {r["solver"]: r for r in data["rows"]}
    # the gradient optimum is no worse than the GA's or the polynomial's (replayed, 1 % slack)
    assert col["collocation"]["objective_replayed"] <= 1.01 * col["ga_paper"]["objective_replayed"]
    assert col["collocation"]["objective_replayed"] <= col["polynomial"]["objective_replayed"]
    for png in ("overlay_tau1.png", "overlay_power1.png", "overlay_v.png"):
        assert (tmp_path / png).exists()


def test_an_interrupted_solver_ends_the_comparison(tmp_path, monkeypatch):
    """Ctrl-C during one solver (here the GA's callback stops it, as a signal does): the solvers
    after it are not run, the comparison of the one run is written, with no figures, and
    ``interrupted`` says so."""
    from sphere_opt.studies import compare

    real = compare.solve

    def stopped_at_once(problem, name, changes, guess=None, progress=False):
        return real(problem, name, changes, guess=guess, progress=progress, callback=lambda p: True)

    monkeypatch.setattr(compare, "solve", stopped_at_once)
    comp = run_compare(PROBLEMS / "straight_power.yaml", tmp_path, solvers=("ga_paper", "collocation"))
    assert comp["interrupted"]
    data = json.loads((tmp_path / "comparison.json").read_text())
    assert data["interrupted"] and [(r["solver"], r["status"]) for r in data["rows"]] == [
        ("ga_paper", "interrupted"),
        ("collocation", "not run"),
    ]
    assert (tmp_path / "ga_paper" / "result.json").exists() and not (tmp_path / "collocation").exists()
    assert not list(tmp_path.glob("*.png")) and not list((tmp_path / "ga_paper").glob("*.png"))


def test_a_solver_that_raised_is_an_error_row_and_counts_as_run(tmp_path, monkeypatch, capsys):
    """A solver that raised is a row with status ``error`` (its message the reason), not one
    that was never started: after a later Ctrl-C, "after k of n solvers" counts it as run."""
    from sphere_opt.cli import main
    from sphere_opt.studies import compare

    real = compare.solve

    def raise_then_stop(problem, name, changes, guess=None, progress=False):
        if name == "ga":
            raise ValueError("the GA could not start\nsecond line")
        return real(problem, name, changes, guess=guess, progress=progress, callback=lambda p: True)

    monkeypatch.setattr(compare, "solve", raise_then_stop)
    code = main(
        [
            "compare",
            str(PROBLEMS / "straight_power.yaml"),
            "--solvers",
            "ga_paper,collocation,hybrid",
            "--out",
            str(tmp_path),
            "--quiet",
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 130 and len(err) == 1 and "after 2 of 3 solvers" in err[0], err
    rows = json.loads((tmp_path / "comparison.json").read_text())["rows"]
    assert [(r["solver"], r["status"]) for r in rows] == [
        ("ga_paper", "error"),
        ("collocation", "interrupted"),
        ("hybrid", "not run"),
    ]
    assert rows[0]["message"] == "the GA could not start" and not rows[0]["success"]
    md = (tmp_path / "comparison.md").read_text()
    assert "| ga_paper | error †1 |" in md and "†1 ga_paper: not a result, the GA could not start" in md


def test_a_callback_stop_is_not_called_a_signal():
    """Collocation stopped by solve()'s callback says so; it names no signal that never came."""
    from sphere_opt.io.config import load_problem
    from sphere_opt.solvers import solve

    problem, _ = load_problem(PROBLEMS / "straight_power.yaml")
    res = solve(problem, "collocation", {"intervals": 30}, callback=lambda p: p.iteration >= 2)
    assert res.status == "interrupted" and res.message.startswith("interrupted (stopped by the callback): ")
    assert "SIG" not in res.message


def _comp():
    ok = {
        "solver": "collocation",
        "success": True,
        "status": "ok",
        "objective": 1.5e-4,
        "objective_replayed": 1.6e-4,
        "max_path_error_pct": 0.0094,
        "message": "IPOPT: Solve_Succeeded in 30 iterations",
    }
    bad = {
        "solver": "ga_paper",
        "success": False,
        "status": "infeasible",
        "objective": 0.5,
        "objective_replayed": 0.6,
        "max_path_error_pct": 189.7,
        "message": "no feasible candidate found (worst constraint on RK4: sweep)",
    }
    return {
        "problem": "circle_3p5",
        "model": "full_3d",
        "paper": {"max_path_error_pct": 3.14, "figures": "Figs 13-15"},
        "choices": [],
        "rows": [ok, bad],
    }


def test_comparison_marks_every_number_of_a_flagged_run_and_sets_the_paper_beside_the_same_quantity():
    md = comparison_markdown(_comp())
    rows = {
        line.split("|")[1].strip(): [c.strip() for c in line.strip("|").split("|")]
        for line in md.splitlines()
        if line.startswith("| ") and not line.startswith("| solver")
    }
    cols = comparison_columns(_comp())
    assert "max_path_error_pct [%] (paper 3.14)" in cols  # the paper's figure names its own quantity and unit
    i = cols.index("max_path_error_pct [%] (paper 3.14)")
    assert rows["collocation"][i] == "0.0094" and rows["collocation"][cols.index("status")] == "ok"
    assert rows["ga_paper"][i] == "189.7 †1" and rows["ga_paper"][cols.index("status")] == "infeasible †1"
    numbers = [c for c in rows["ga_paper"][1:] if c[:1].isdigit()]
    assert numbers and all(c.endswith("†1") for c in numbers)  # no infeasible number reads as a result
    assert "†1 ga_paper: not a result, no feasible candidate found (worst constraint on RK4: sweep)" in md
    assert not any(c.endswith("†1") for c in rows["collocation"])


def test_collocation_front_through_an_executor():
    """The sweep climbs from the least-peak-power end; a cap below that end is reported
    infeasible, unsolved; a process pool gives the serial answer; a thread pool is refused."""
    caps = [2.0, 4.0, 5.0, 6.604, 9.0]
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as ex:
        front = collocation_front(PROBLEMS / "straight_time.yaml", caps, executor=ex, n_chains=2)
    with ThreadPoolExecutor(max_workers=2) as ex, pytest.raises(ValueError, match="not thread-safe"):
        collocation_front(PROBLEMS / "straight_time.yaml", caps, executor=ex)
    serial = collocation_front(PROBLEMS / "straight_time.yaml", caps, executor=None, n_chains=2)
    end = [r for r in front if r.get("end_point")]
    assert len(end) == 1 and end[0]["success"]
    p_min = end[0]["cap"]
    assert 2.0 < p_min < 4.0, p_min  # the least peak power over T in [1, 15] s
    assert front[0]["cap"] == 2.0 and not front[0]["success"] and "infeasible" in front[0]["message"]
    solved = front[1:]
    assert [r["cap"] for r in solved] == sorted([p_min, *caps[1:]])
    assert all(r["success"] for r in solved), [r["message"] for r in solved]
    T = np.array([r["final_time"] for r in solved])
    assert np.all(np.diff(T) < 0), T  # a looser cap never takes longer
    pts = np.array([[r["final_time"], r["peak_power"]] for r in solved])
    assert non_dominated(pts).all()
    np.testing.assert_allclose(T, [r["final_time"] for r in serial[1:]], rtol=1e-6)


@pytest.mark.slow
def test_nsga_front_is_non_dominated_and_collocation_dominates_it():
    """NSGA-II (T a gene) traces a non-dominated time-power front; at each of its peak powers the
    collocation sweep finds a time no longer than the GA's (0.5 % slack for the GA's RK4 grid)."""
    from sphere_opt.studies.pareto import nsga_front

    pts, stats = nsga_front(PROBLEMS / "straight_time.yaml", {"pop_size": 24, "n_gen": 30, "n_runs": 1, "seed": 3})
    assert len(pts) >= 2, stats
    G = np.array([[p["final_time"], p["peak_power"]] for p in pts])
    assert non_dominated(G).all()
    caps = sorted({round(float(p), 4) for p in G[:, 1]})[:4]
    front = collocation_front(PROBLEMS / "straight_time.yaml", caps, executor=None, n_chains=1)
    for r in (r for r in front if not r.get("end_point")):
        assert r["success"]
        t_ga = G[np.isclose(np.round(G[:, 1], 4), r["cap"]), 0].min()
        assert r["final_time"] <= 1.005 * t_ga, (r, t_ga)


def _no_solving(monkeypatch):
    import sphere_opt.studies.compare as compare

    def must_not_run(*a, **k):
        pytest.fail("compare solved before its checks")

    monkeypatch.setattr(compare, "solve", must_not_run)


def test_compare_checks_sizes_before_solving(tmp_path, capsys, monkeypatch):
    from sphere_opt.cli import main

    _no_solving(monkeypatch)
    p = tmp_path / "p.yaml"
    p.write_text((PROBLEMS / "straight_power.yaml").read_text() + "\noutput_dt: 1.0e-6\n")
    assert main(["compare", str(p), "--out", str(tmp_path / "c"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "the limit is" in err and err.count("\n") == 1, err
    assert not (tmp_path / "c").exists()


def test_compare_out_needs_force(tmp_path, capsys, monkeypatch):
    from sphere_opt.cli import main

    _no_solving(monkeypatch)
    out = tmp_path / "c"
    out.mkdir()
    (out / "old.txt").write_text("x")
    argv = ["compare", str(PROBLEMS / "straight_power.yaml"), "--out", str(out), "--quiet", "--solvers", "collocation"]
    assert main(argv) == 2 and "--force" in capsys.readouterr().err
    assert main([*argv, "--force"]) == 2 and "not a comparison folder" in capsys.readouterr().err
    assert (out / "old.txt").read_text() == "x"  # never deleted
    f = tmp_path / "a_file"
    f.write_text("x")
    assert main([*argv[:3], str(f), *argv[4:]]) == 2 and "not a folder" in capsys.readouterr().err


def test_compare_force_replaces_an_earlier_comparison(tmp_path, capsys):
    from sphere_opt.cli import main

    out = tmp_path / "c"
    out.mkdir()
    (out / "comparison.json").write_text("{}")
    (out / "ga_paper").mkdir()  # a row of the earlier comparison that this one does not run
    argv = [
        "compare",
        str(PROBLEMS / "straight_power_exact.yaml"),
        "--out",
        str(out),
        "--quiet",
        "--solvers",
        "collocation",
        "--force",
    ]
    assert main(argv) == 0, capsys.readouterr().err
    assert not (out / "ga_paper").exists() and (out / "collocation" / "result.json").exists()

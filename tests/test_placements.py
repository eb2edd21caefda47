"""The `_paper` circles' placements: the one each file sets is shown feasible under the paper's
bounds 0 <= tau <= 6 N m by benchmarks/placements.py (collocation under those bounds, replayed),
and collocation on circle_3p5_paper itself reproduces it (slow)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sphere_opt.io.config import load_config

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
RESULTS = ROOT / "benchmarks" / "results" / "placements.json"
PAPER_CIRCLES = ["circle_3p5_paper", "circle_4p5_offpath_paper", "circle_4p5_power_paper"]


def _record(name: str) -> dict:
    """placements.json's feasible record of the file's own placement (centre, direction)."""
    cfg = load_config(PROBLEMS / f"{name}.yaml")
    recs = json.loads(RESULTS.read_text())["problems"][name]["placements"]
    mine = [
        r
        for r in recs
        if r["feasible"] and tuple(r["center"]) == tuple(cfg.path.center) and r["direction"] == cfg.path.direction
    ]
    assert mine, f"{name}: no feasible record for centre {cfg.path.center} {cfg.path.direction} in {RESULTS.name}"
    return mine[0]


@pytest.mark.parametrize("name", PAPER_CIRCLES)
def test_the_files_placement_is_recorded_feasible(name):
    rec = _record(name)
    fine = rec["fine"]
    assert fine["success"] and fine["message"].startswith(("IPOPT: Solve_Succeeded", "IPOPT: Solved_To_Acceptable"))
    assert ", but" not in fine["message"]  # the replay agrees: nothing flagged after IPOPT's verdict
    for lo, hi in fine["replayed_tau_range"]:  # the replayed torques within the paper's [0, 6] N m
        assert -1e-6 <= lo and hi <= 6.0 + 1e-6
    assert abs(fine["replayed_swept_angle"] - 2 * 3.141592653589793) < 0.01  # once around, as the file asks


def test_circle_3p5_papers_record_used_the_files_own_options():
    rec = _record("circle_3p5_paper")
    assert rec["collocation_changes"] == {}  # the file's collocation section, as `solve --solver collocation` runs it


def test_torque_signs_set_off_into_minus_x_plus_y_and_turn_right():
    """The physical argument the placements rest on: tau1 >= 0 pushes along -x, tau2 >= 0 along
    +y, and together they turn the robot right (clockwise)."""
    signs = {
        tuple(s["tau"]): s for s in json.loads(RESULTS.read_text())["problems"]["circle_3p5_paper"]["torque_signs"]
    }
    assert abs(abs(signs[(0.5, 0.0)]["heading_at_1s_deg"]) - 180.0) < 1.0
    assert abs(signs[(0.0, 0.5)]["heading_at_1s_deg"] - 90.0) < 1.0
    assert signs[(0.5, 0.2)]["turn"] == signs[(0.5, 0.5)]["turn"] == "right (cw)"


@pytest.mark.slow
def test_collocation_follows_circle_3p5_paper_under_the_papers_bounds(tmp_path):
    """The proof itself, as ``solve problems/circle_3p5_paper.yaml --solver collocation`` runs it
    (about 1.5 min): IPOPT converges, the CVODES replay agrees, the replayed torques stay within
    [0, 6] N m and the largest radial error is far below the paper's 3.14 %."""
    import numpy as np

    from sphere_opt.cli import main

    assert (
        main(
            [
                "solve",
                str(PROBLEMS / "circle_3p5_paper.yaml"),
                "--solver",
                "collocation",
                "--quiet",
                "--no-figures",
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 0
    )
    d = json.loads((tmp_path / "o" / "result.json").read_text())
    assert d["success"] and d["status"] == "success", d["message"]
    rep = d["replay"]["metrics"]
    assert rep["max_path_error"] < 0.005 and abs(rep["swept_angle"] - 2 * np.pi) < 0.01  # 5 mm; measured 0.77 mm
    tau = np.genfromtxt(tmp_path / "o" / "trajectory.csv", delimiter=",", names=True, usecols=("tau1", "tau2"))
    for k in ("tau1", "tau2"):  # the replayed torques within the paper's bounds
        assert -1e-6 <= tau[k].min() and tau[k].max() <= 6.0 + 1e-6
    rec = _record("circle_3p5_paper")["fine"]
    assert abs(rep["max_path_error"] - rec["replayed_max_path_error"]) < 1e-3  # the recorded proof, reproduced


def test_tau_bounds_is_a_warm_up_stage_option_only():
    """The continuation circle_3p5_paper uses: a stage may solve under other torque bounds, the
    result itself never (it is judged under the problem's own)."""
    from sphere_opt.io.config import load_problem
    from sphere_opt.solvers import collocation as colloc

    opts = colloc.Options(warm_up=[{"tau_bounds": [-6.0, 6.0]}])
    assert opts.stage(0).tau_bounds == (-6.0, 6.0) and opts.tau_bounds is None
    with pytest.raises(ValueError, match="lo < hi"):
        colloc.Options(warm_up=[{"tau_bounds": [6.0, 0.0]}])
    problem, _ = load_problem(PROBLEMS / "circle_3p5_paper.yaml")
    with pytest.raises(ValueError, match="warm_up stages only"):
        colloc.solve(problem, colloc.Options(tau_bounds=(-6.0, 6.0)))

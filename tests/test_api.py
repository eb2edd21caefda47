"""The library API: the CLI and solve() agree, the README's examples run, results reload, dense
output, callbacks, and clear errors on misuse."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import sphere_opt
from sphere_opt import Result, load_problem, solve
from sphere_opt.cli import main
from sphere_opt.core.stats import Stats, Status
from sphere_opt.io.result import load_result, save_result
from sphere_opt.solvers import Progress, registry

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"


def readme_library_blocks() -> list[str]:
    """The Python blocks of the README's section "As a library" (from "The same as a library" on)."""
    text = (ROOT / "README.md").read_text()
    start = text.index("The same as a library")
    section = text[start : text.index("\n## ", start)]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def cli_result(tmp_path, problem: Path, *extra) -> dict:
    """result.json of ``sphere-opt solve``; its exit status says whether it succeeded."""
    out = tmp_path / f"cli_{problem.stem}"
    rc = main(["solve", str(problem), "--out", str(out), "--quiet", "--no-figures", *extra])
    d = json.loads((out / "result.json").read_text())
    assert rc == (0 if d["success"] else 1)
    return d


def as_json(d: dict) -> dict:
    return json.loads(json.dumps(d, default=float))


def assert_same_answer(cli: dict, res: Result) -> None:
    lib = as_json(res.to_dict())
    assert (cli["solver"], cli["status"], cli["success"]) == (lib["solver"], lib["status"], lib["success"])
    assert cli["metrics"] == lib["metrics"]
    assert cli.get("replay") == lib.get("replay")
    assert cli["settings"] == lib["settings"]


# --- CLI and library agree ---------------------------------------------------------------------


def test_cli_and_library_agree_on_straight_power(tmp_path):
    cli = cli_result(tmp_path, PROBLEMS / "straight_power.yaml")
    problem, _ = load_problem(PROBLEMS / "straight_power.yaml")
    res = solve(problem)
    assert cli["success"] and res.settings["intervals"] == 100  # the file's section, not the default 60
    assert_same_answer(cli, res)


# Every problem file, each solved by the CLI and by solve() with its own settings, except for the
# same --set on both sides where the full solve takes a minute or more and tests nothing more
# about the agreement: the GA files at a tenth of their generations, and the two N = 200 circles
# on N = 50 without warm-up stage or check points (test_collocation's slow tier solves both in
# full), and the figure-eight and waypoint paths on N = 50 (test_paths solves them in full). The
# answers must agree whether or not the solve succeeds (a GA at this budget may end infeasible).
COARSE = ["collocation.intervals=50", "collocation.warm_up=[]", "collocation.check_points=0"]
SLOW_SETS = {
    "circle_3p5_paper": ["ga.n_gen=10"],
    "circle_4p5_offpath_paper": ["ga.n_gen=10"],
    "circle_4p5_power_paper": ["ga.n_gen=10", "ga.stage2_n_gen=10"],
    "circle_4p5_offpath": COARSE,
    "circle_4p5_power": COARSE,
    "figure8": ["collocation.intervals=50"],
    "waypoints": ["collocation.intervals=50"],
}


@pytest.mark.slow
@pytest.mark.parametrize("path", sorted(PROBLEMS.glob("*.yaml")), ids=lambda p: p.stem)
def test_cli_and_library_agree_on_every_problem(tmp_path, path):
    sets = SLOW_SETS.get(path.stem, [])
    cli = cli_result(tmp_path, path, *[a for s in sets for a in ("--set", s)])
    problem, _ = load_problem(path, sets)
    assert_same_answer(cli, solve(problem))


def test_readme_library_example_runs_and_prints_the_cli_numbers(tmp_path, monkeypatch, capsys):
    blocks = readme_library_blocks()
    assert len(blocks) == 1, "the README's library example (the Python-only problem is in docs/tutorials)"
    cli = cli_result(tmp_path, PROBLEMS / "straight_power.yaml")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "problems").symlink_to(PROBLEMS)
    ns: dict = {}
    exec(compile(blocks[0], "README block 1", "exec"), ns)
    printed = capsys.readouterr().out.splitlines()
    assert float(printed[-1]) == cli["replay"]["metrics"]["peak_power1"]
    assert str(ns["result"]) in "\n".join(printed)
    assert (tmp_path / "out" / "straight_power" / "result.json").exists()
    assert ns["ga"].solver == "ga" and ns["ga"].stats.iterations == 2 * 10


# --- results you can come back to --------------------------------------------------------------


@pytest.fixture(scope="module")
def straight():
    return load_problem(PROBLEMS / "straight_power.yaml")[0]


def test_result_load_round_trips_with_replay(tmp_path, straight):
    res = solve(straight, "collocation", {"intervals": 40})
    save_result(res, tmp_path / "r", figures=False)
    back = load_result(tmp_path / "r")
    assert back.replay is not None
    for a, b in ((res.trajectory, back.trajectory), (res.replay, back.replay)):
        assert np.array_equal(a.t, b.t) and np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
        assert np.array_equal(a.work, b.work)
    assert back.metrics == res.metrics and back.replay_metrics == res.replay_metrics
    assert (back.status, back.solver_status, back.success, back.message) == (
        res.status,
        res.solver_status,
        res.success,
        res.message,
    )
    assert back.stats.iterations == res.stats.iterations and back.stats.evaluations == res.stats.evaluations
    assert np.array_equal(back.control_params, res.control_params)
    assert back.problem.solver_options["collocation"] == straight.solver_options["collocation"]


def test_result_load_round_trips_a_ga_history(tmp_path, straight):
    res = solve(straight, "ga", {"n_gen": 3, "n_runs": 1, "pop_size": 8})
    save_result(res, tmp_path / "g", figures=False)
    back = load_result(tmp_path / "g")
    assert back.history["best"] == res.history["best"]
    assert back.replay_metrics == res.replay_metrics and back.stats.seed == 1


def test_result_load_refuses_a_folder_without_result(tmp_path):
    with pytest.raises(ValueError, match="no result.json"):
        load_result(tmp_path)


def test_result_load_detects_a_problem_changed_after_loading(tmp_path, straight):
    """A problem changed in Python keeps its file's problem_source; reloading on the rebuilt
    (unchanged) problem would recompute other metrics, so it is refused unless the problem is
    passed."""
    import dataclasses

    changed = dataclasses.replace(straight, bounds=dataclasses.replace(straight.bounds, power=3.0))
    res = solve(changed, "polynomial")
    save_result(res, tmp_path / "p", figures=False)
    with pytest.raises(ValueError, match="not the problem solved"):
        load_result(tmp_path / "p")
    assert load_result(tmp_path / "p", changed).replay_metrics == res.replay_metrics


def test_dense_output_interpolates_between_samples():
    """The forward simulation (Fig. 4, the pendulum spinning at up to 17 rad/s) sampled at
    0.04 s, interpolated at the midpoints, against the same CVODES run sampled at 0.02 s: each
    Hermite state is within 0.5 % of its range (absolute floor 1e-9), ten times closer than linear
    interpolation of the same samples, and exact at the samples."""
    problem, _ = load_problem(PROBLEMS / "paper_fig4_forward.yaml")
    coarse = solve(problem, options={"output_dt": 0.04})
    fine = solve(problem, options={"output_dt": 0.02})
    mid = fine.trajectory.t[1:-1:2]
    dense = coarse.at(mid)
    ref = fine.trajectory.x[:, 1:-1:2]
    scale = np.max(np.abs(ref), axis=1) + 1e-9
    err = np.max(np.abs(dense.x - ref), axis=1)
    lin = np.max(np.abs(np.vstack([np.interp(mid, coarse.trajectory.t, r) for r in coarse.trajectory.x]) - ref), axis=1)
    assert np.all(err < 5e-3 * scale), err / scale
    assert np.max(err) < np.max(lin) / 10, (err, lin)
    assert np.array_equal(coarse.at(coarse.trajectory.t[5]).x[:, 0], coarse.trajectory.x[:, 5])
    with pytest.raises(ValueError, match="sampled on"):
        coarse.at(problem.horizon.T + 1.0)


def test_print_result_is_a_short_summary(straight):
    res = solve(straight, "polynomial")
    text = str(res)
    assert "status: success" in text and "polynomial" in text and "wall_time" in text
    assert len(text.splitlines()) <= 12 and repr(res) == text


def test_typed_stats_and_status(straight):
    res = solve(straight, "collocation", {"intervals": 40})
    assert isinstance(res.stats, Stats) and isinstance(res.status, Status)
    assert res.status is Status.SUCCESS and res.solver_status == "Solve_Succeeded"
    assert res.stats.iterations >= 1 and res.stats.evaluations >= res.stats.iterations
    assert res.stats.build_time_s >= 0 and res.stats.solve_time_s > 0 and res.stats.replay_time_s > 0
    d = res.to_dict()
    assert d["status"] == "success" and d["stats"]["iterations"] == res.stats.iterations
    assert d["stats"]["n_variables"] == res.stats.solver["n_variables"] == res.stats["n_variables"]


# --- callbacks ----------------------------------------------------------------------------------


def test_collocation_callback_each_iteration_and_stop(straight):
    seen: list[Progress] = []
    res = solve(straight, "collocation", {"intervals": 40}, callback=seen.append)
    assert [p.iteration for p in seen] == list(range(res.stats.iterations + 1))  # iteration 0 = the start
    assert all(p.solver == "collocation" and np.isfinite(p.objective) for p in seen)
    assert seen[-1].violation < 1e-6 < seen[0].violation
    stopped = solve(straight, "collocation", {"intervals": 40}, callback=lambda p: p.iteration >= 3)
    assert stopped.status is Status.INTERRUPTED and stopped.solver_status == "User_Requested_Stop"
    assert stopped.stats.iterations == 3 and not stopped.success


def test_callback_errors_propagate(straight):
    def boom(p):
        raise RuntimeError("from the callback")

    with pytest.raises(RuntimeError, match="from the callback"):
        solve(straight, "collocation", {"intervals": 40}, callback=boom)


def test_ga_callback_each_generation_and_stop(straight):
    seen: list[Progress] = []
    res = solve(straight, "ga", {"n_gen": 4, "n_runs": 1, "pop_size": 8}, callback=seen.append)
    assert [p.iteration for p in seen] == [1, 2, 3, 4] and res.stats.iterations == 4
    assert [p.objective for p in seen] == res.history["best"]
    assert [p.evaluations for p in seen] == res.history["n_evals"]
    stopped = solve(straight, "ga", {"n_gen": 10, "n_runs": 1, "pop_size": 8}, callback=lambda p: p.iteration == 2)
    assert stopped.status is Status.INTERRUPTED and stopped.stats.iterations == 2


# --- misuse: one clear error naming the argument -----------------------------------------------


@pytest.mark.parametrize(
    "call, error, fragment",
    [
        (lambda p: solve(str(PROBLEMS / "straight_power.yaml")), TypeError, "load_problem"),
        (lambda p: solve(p, ["ga"]), TypeError, "solver: expected one solver name"),
        (lambda p: solve(p, "nope"), ValueError, "unknown solver 'nope'"),
        (lambda p: solve(p, "ga", registry.get("collocation").Options()), TypeError, "collocation.Options"),
        (lambda p: solve(p, "ga", 42), TypeError, "options: expected None, a dict"),
        (lambda p: solve(p, "ga", {"n_gen": True}), ValueError, "options: n_gen"),
        (lambda p: solve(p, "ga", {"popsize": 3}), ValueError, "options: popsize"),
        (lambda p: solve(p, "ga", guess=42), TypeError, "guess: expected a Result"),
        (lambda p: solve(p, "polynomial", guess=solve(p, "polynomial")), ValueError, "guess: solver 'polynomial'"),
        (lambda p: solve(p, "collocation", callback=3), TypeError, "callback: expected a function"),
        (lambda p: solve(p, "polynomial", callback=print), ValueError, "callback: solver 'polynomial'"),
    ],
)
def test_library_misuse_is_a_clear_error(straight, call, error, fragment):
    with pytest.raises(error, match=re.escape(fragment)):
        call(straight)


def test_counts_are_strict_integers(tmp_path):
    text = (PROBLEMS / "straight_power.yaml").read_text() + "\npolynomial: {n_samples: true}\n"
    (tmp_path / "p.yaml").write_text(text)
    with pytest.raises(sphere_opt.ConfigError, match="polynomial.n_samples"):
        load_problem(tmp_path / "p.yaml")
    with pytest.raises(sphere_opt.ConfigError, match="ga.n_gen"):
        load_problem(PROBLEMS / "straight_power.yaml", ["ga.n_gen=true"])


# --- the registry -------------------------------------------------------------------------------


def test_registry_is_the_one_list():
    from sphere_opt.cli.parser import build_parser
    from sphere_opt.io.schema import ProblemCfg

    names = registry.names()
    assert set(names) == {"simulate", "collocation", "ga", "polynomial"} | set(names)
    for spec in registry.specs():
        field = ProblemCfg.model_fields[spec.section]
        assert spec.Options in field.annotation.__args__  # the section is the solver's own Options
    solve_parser = build_parser()._subparsers._group_actions[0].choices["solve"]
    (solver_arg,) = [a for a in solve_parser._actions if a.dest == "solver"]
    assert tuple(solver_arg.choices) == names
    problem, _ = load_problem(PROBLEMS / "paper_fig4_forward.yaml")
    assert set(problem.solver_options) == set(names)
    assert registry.get("simulate").section == "integrator"

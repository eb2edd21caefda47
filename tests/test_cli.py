"""The command line and problem files: end to end, and clear one-line errors on bad input."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sphere_opt.cli import main
from sphere_opt.io.config import ConfigError, load_problem

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"

REQUIRED = ["t", "x", "y", "phi", "theta", "psi", "lam", "xi", "lam_dot", "xi_dot", "tau1", "tau2", "power1", "power2"]


def test_fig4_end_to_end(tmp_path):
    out = tmp_path / "fig4"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphere_opt",
            "solve",
            str(PROBLEMS / "paper_fig4_forward.yaml"),
            "--out",
            str(out),
            "--quiet",
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    res = json.loads((out / "result.json").read_text())
    for k in ("problem", "model", "solver", "success", "message", "wall_time_s", "versions", "metrics"):
        assert k in res
    assert res["success"] is True and res["model"] == "full_3d"
    for k in ("sphere_opt", "casadi", "numpy"):
        assert k in res["versions"]
    m = res["metrics"]
    for k in ("final_position", "distance", "peak_power1", "peak_power2", "energy_work_residual"):
        assert k in m
    assert m["energy_work_residual"] < 1e-5
    assert m["distance"] >= np.hypot(*m["final_position"]) - 1e-9
    with open(out / "trajectory.csv") as fh:
        header = next(csv.reader(fh))
    assert set(REQUIRED) <= set(header)
    for png in ("path.png", "angles.png", "torques.png", "powers.png"):
        assert (out / png).stat().st_size > 1000


def _write(tmp_path, text):
    p = tmp_path / "p.yaml"
    p.write_text(text)
    return str(p)


OPT = "kind: optimize\nmodel: {name: planar_exact}\nhorizon: {T: 1}\nterminal: {x: 0.5}\n"
BASE = (
    "kind: simulate\nmodel: {name: full_3d}\nfinal_time: 1.0\ntorques:\n"
    "  tau1: {type: constant, value: 1}\n  tau2: {type: constant, value: 1}\n"
)


@pytest.mark.parametrize(
    "text, fragment",
    [
        (BASE + "bogus: 1\n", "bogus: unknown key"),
        (BASE.replace("final_time: 1.0", "final_time: soon"), "final_time"),
        (BASE.replace("final_time: 1.0", "final_time: -3"), "greater than 0"),
        (BASE + "integrator: {method: euler}\n", "integrator.method"),
        (BASE + "integrator: {rtol: 2}\n", "integrator.rtol"),
        (BASE.replace("full_3d", "planar_exact"), "needs exactly"),
        (BASE + "initial_state: {omega: [0, 1, 0], velocity: [0.1, 0]}\n", "rolling constraint"),
        (BASE + "initial_state: {alpha: 0.1}\n", "not a state quantity"),
        (BASE.replace("{name: full_3d}", "{name: full_3d, params: {Mp: -1}}"), "model.params.Mp"),
        ("kind: simulate\nmodel: {name: full_3d}\n", "needs torques"),
        ("- just\n- a list\n", "mapping"),
        ("kind: [unclosed\n", "invalid YAML"),
        ("!!python/object/apply:os.system ['echo pwned']\n", "invalid YAML"),
        (OPT + "collocation: {warm_up: [{intervals: 1}]}\n", "collocation.warm_up.intervals"),
        (OPT + "collocation: {warm_up: [{nope: 50}]}\n", "collocation.warm_up.nope: unknown key"),
    ],
)
def test_bad_config_gives_one_line_error(tmp_path, capsys, text, fragment):
    rc = main(["solve", _write(tmp_path, text), "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert fragment in err


def test_missing_file_is_a_clean_error(capsys):
    assert main(["validate", "no/such/file.yaml"]) == 2
    assert "no such file" in capsys.readouterr().err


def test_every_problem_file_validates():
    files = sorted(PROBLEMS.glob("*.yaml"))
    assert files
    for f in files:
        problem, cfg = load_problem(f)
        assert problem.name == f.stem
        assert cfg.choices, f"{f.name} documents no choices"


def test_schema_command(capsys):
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert "properties" in schema and "kind" in schema["properties"]


def test_initial_state_from_euler_angles(tmp_path):
    problem, _ = load_problem(
        _write(tmp_path, BASE + "initial_state: {theta: 0.3, omega: [0, 2, 0], velocity: [1.0, 0]}\n")
    )
    rep = problem.model.evaluate_report(problem.x0[:, None], np.zeros((2, 1)))
    assert abs(rep["theta"][0] - 0.3) < 1e-12 and abs(rep["vx"][0] - 1.0) < 1e-12


def test_unknown_boundary_quantity_rejected(tmp_path):
    text = "kind: optimize\nmodel: {name: planar_exact}\nhorizon: {T: 1}\nterminal: {speed: 1}\n"
    with pytest.raises(ConfigError, match="unknown quantity 'speed'"):
        load_problem(_write(tmp_path, text))


# --- command-line options: --set, --seed, --guess, --verbose, --version, plot, compare ----------

STRAIGHT = str(PROBLEMS / "straight_power.yaml")


def test_set_overrides_are_validated_like_the_file(capsys):
    problem, cfg = load_problem(STRAIGHT, ["collocation.intervals=50", "bounds.tau=[-3,3]", "ga.seed=7"])
    assert problem.solver_options["collocation"].intervals == 50 and cfg.collocation.intervals == 50
    assert problem.solver_options["collocation"].degree == 3  # the rest of the file's section kept
    assert problem.bounds.tau == (-3.0, 3.0) and problem.solver_options["ga"].seed == 7
    for bad, fragment in (
        ("collocation.intervals=abc", "collocation.intervals"),
        ("bounds.tau=[3,-3]", "bounds"),
        ("collocation.nope=1", "collocation.nope: unknown key"),
        ("intervals", "KEY.PATH=VALUE"),
        ("kind.x=1", "kind is not a mapping"),
    ):
        assert main(["validate", STRAIGHT, "--set", bad]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and err.count("\n") == 1 and fragment in err, err


def test_seed_version_and_verbose(tmp_path, capsys):
    out = tmp_path / "g"
    args = [
        "solve",
        STRAIGHT,
        "--solver",
        "ga",
        "--set",
        "ga.n_gen=3",
        "--set",
        "ga.n_runs=1",
        "--seed",
        "4",
        "--out",
        str(out),
        "--no-figures",
        "--verbose",
    ]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert re.search(r"^\s+3 \|\s+\d+ \|", text, flags=re.M), text  # the per-generation table
    assert json.loads((out / "result.json").read_text())["stats"]["seed"] == 4
    assert main(["solve", STRAIGHT, "--seed", "4", "--out", str(tmp_path / "c"), "--quiet"]) == 2
    assert "--seed: solver 'collocation' has no seed" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    from sphere_opt import __version__

    assert __version__ in capsys.readouterr().out


def test_verbose_shows_ipopts_log(tmp_path, capfd):
    main(
        [
            "solve",
            STRAIGHT,
            "--set",
            "collocation.intervals=30",
            "--verbose",
            "--no-figures",
            "--out",
            str(tmp_path / "v"),
        ]
    )
    assert "Number of Iterations" in capfd.readouterr().out


def test_plot_and_guess_from_a_saved_result(tmp_path, capsys):
    first = tmp_path / "first"
    assert (
        main(["solve", STRAIGHT, "--set", "collocation.intervals=40", "--out", str(first), "--no-figures", "--quiet"])
        == 0
    )
    assert main(["plot", str(first), "--quiet"]) == 0
    assert all((first / f).stat().st_size > 1000 for f in ("path.png", "torques.png", "powers.png"))
    warm = tmp_path / "warm"
    assert (
        main(
            [
                "solve",
                STRAIGHT,
                "--set",
                "collocation.intervals=40",
                "--guess",
                str(first),
                "--out",
                str(warm),
                "--no-figures",
                "--quiet",
            ]
        )
        == 0
    )
    a, b = (json.loads((d / "result.json").read_text())["stats"] for d in (first, warm))
    assert b["guess"] == "trajectory" and b["iterations"] < a["iterations"]
    assert main(["plot", str(tmp_path / "nothing")]) == 2
    assert (
        main(["solve", STRAIGHT, "--guess", str(tmp_path / "nothing"), "--out", str(tmp_path / "w2"), "--quiet"]) == 2
    )
    assert "--guess" in capsys.readouterr().err


def test_compare_refuses_unknown_solvers_and_fails_on_a_failed_solver(tmp_path, capsys):
    assert main(["compare", STRAIGHT, "--solvers", "collocation,nope", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown solver 'nope'" in err
    text = (
        (PROBLEMS / "straight_power.yaml")
        .read_text()
        .replace("collocation: {scheme: radau, degree: 3, intervals: 100}", "collocation: {intervals: 30, max_iter: 2}")
    )
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    assert main(["compare", str(bad), "--solvers", "polynomial,collocation", "--out", str(tmp_path / "c")]) == 1
    out, err = capsys.readouterr()
    assert "[1/2] polynomial: solving" in out and "[2/2] collocation: failed" in out
    assert "1 of 2 solvers failed: collocation" in err


def test_schema_describes_every_solver_option(capsys):
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    from sphere_opt.solvers import registry

    for spec in registry.specs():
        ref = schema["properties"][spec.section]["anyOf"][0]["$ref"].split("/")[-1]
        props = schema["$defs"][ref]["properties"]
        assert set(props) == set(spec.Options.model_fields)
        for name, p in props.items():
            assert p.get("description"), f"{spec.section}.{name} has no description"
    assert "[s]" in schema["$defs"][ref]["properties"]["output_dt"]["description"]


@pytest.mark.parametrize(
    "argv",
    [
        ["--seed", "-1"],
        ["--jobs", "0"],
        ["--jobs", "2", "--dask", "tcp://127.0.0.1:1"],
        ["--max-memory", "nan"],
        ["--max-work", "inf"],
        ["--max-memory", "-1"],
    ],
)
def test_a_bad_command_line_exits_2_before_solving(argv, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["solve", str(PROBLEMS / "straight_power.yaml"), "--out", str(tmp_path / "o"), *argv])
    assert exc.value.code == 2
    assert not (tmp_path / "o").exists()


def test_guess_of_another_model_or_for_a_solver_without_guesses_exits_2(tmp_path, capsys):
    folder = tmp_path / "full"
    assert (
        main(
            [
                "solve",
                str(PROBLEMS / "paper_fig4_forward.yaml"),
                "--out",
                str(folder),
                "--quiet",
                "--no-figures",
                "--set",
                "final_time=0.5",
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "solve",
                str(PROBLEMS / "straight_power.yaml"),
                "--out",
                str(tmp_path / "a"),
                "--quiet",
                "--guess",
                str(folder),
            ]
        )
        == 2
    )
    assert "a result of model full_3d" in capsys.readouterr().err
    assert (
        main(
            [
                "solve",
                str(PROBLEMS / "paper_fig4_forward.yaml"),
                "--out",
                str(tmp_path / "b"),
                "--quiet",
                "--guess",
                str(folder),
            ]
        )
        == 2
    )
    assert "takes no guess" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()

"""Issue 29: non-finite and ill-posed numbers refused where they enter (a problem file, a ``--set``,
the library's own types), as one-line ConfigErrors naming the key."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sphere_opt.core.errors import ConfigError
from sphere_opt.core.problem import Bounds, Horizon, Objective
from sphere_opt.io.config import load_config, load_problem

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
STRAIGHT = PROBLEMS / "straight_power.yaml"

# every way YAML spells a non-finite number: with a dot it is a float, without one a string that
# pydantic would read as a float
NON_FINITE = [".inf", "-.inf", ".nan", ".NaN", "inf", "-inf", "+inf", "nan", "NaN", "Infinity", "-Infinity", "INF"]
# float-valued keys of the file and of every solver section, as --set paths
FLOAT_KEYS = [
    "horizon.T",
    "output_dt",
    "terminal.x",
    "initial.tau1",
    "bounds.tau_rate",
    "model.params.Rs",
    "ga.eq_tol",
    "ga.output_dt",
    "ga.dt",
    "ga.sweep_tol",
    "ga.bc_tol.x",
    "shooting.eq_tol",
    "shooting.output_dt",
    "collocation.tol",
    "collocation.output_dt",
    "collocation.regularization",
    "collocation.ipopt.tol",
    "collocation.ipopt.mu_init",
    "polynomial.output_dt",
]
PAIR_KEYS = ["bounds.tau", "ga.tau_bounds", "shooting.tau_bounds", "collocation.tau_bounds"]
QUICK = settings(max_examples=40, deadline=None, derandomize=True, database=None)


@QUICK
@given(st.sampled_from(FLOAT_KEYS), st.sampled_from(NON_FINITE))
def test_set_refuses_non_finite_numbers(key, text):
    with pytest.raises(ConfigError, match=r"must be a finite number") as exc:
        load_config(STRAIGHT, [f"{key}={text}"])
    assert "\n" not in str(exc.value) and key.rsplit(".", 1)[-1] in str(exc.value)


@QUICK
@given(st.sampled_from(PAIR_KEYS), st.sampled_from(NON_FINITE), st.booleans())
def test_non_finite_bounds_refused(key, text, first):
    pair = f"[{text}, 1]" if first else f"[-1, {text}]"
    with pytest.raises(ConfigError, match=r"must be a finite number"):
        load_config(STRAIGHT, [f"{key}={pair}"])


@pytest.mark.parametrize("text", NON_FINITE)
def test_warm_up_stage_refuses_non_finite_bounds(text):
    with pytest.raises(ConfigError, match=r"warm_up(.0)?.tau_bounds.0: must be a finite number"):
        load_config(STRAIGHT, [f"collocation.warm_up=[{{tau_bounds: [{text}, 1]}}]"])


def test_set_value_gets_the_document_check():
    with pytest.raises(ConfigError, match=r"with --set: horizon.T: must be a finite number"):
        load_config(STRAIGHT, ["horizon.T=.inf"])
    deep = "[" * 40 + "]" * 40
    with pytest.raises(ConfigError, match="nested more than"):
        load_config(STRAIGHT, [f"paper.x={deep}"])


def test_library_options_refuse_non_finite():
    from sphere_opt.solvers import options_for

    problem, _ = load_problem(STRAIGHT)
    for name, opts in (
        ("ga", {"eq_tol": math.inf}),
        ("ga", {"output_dt": "inf"}),
        ("collocation", {"ipopt": {"tol": "nan"}}),
        ("shooting", {"tau_bounds": (-math.inf, 1)}),
    ):
        with pytest.raises(ConfigError, match="finite"):
            options_for(problem, name, opts)


CASADI_LBX = (
    "Error in Function::call for 'collocation' [IpoptInterface] at .../casadi/core/function.cpp:1655:\n"
    "Error in Function::call for 'collocation' [IpoptInterface] at .../casadi/core/function.cpp:514:\n"
    '.../casadi/core/nlpsol.cpp:731: Assertion "lb <= ub && lb!=inf && ub!=-inf" failed:\n'
    "Ill-posed problem detected: LBX[0] <= UBX[0] was violated. Got LBX[0]=1 and UBX[0] = 0."
)


def test_one_line_gives_casadi_errors_cause():
    from sphere_opt.core.errors import one_line

    assert one_line(RuntimeError(CASADI_LBX)) == (
        "collocation: Ill-posed problem detected: LBX[0] <= UBX[0] was violated. Got LBX[0]=1 and UBX[0] = 0."
    )
    cvodes = (
        "Error in Function::call for 'F' [CvodesInterface] at .../casadi/core/function.cpp:1655:\n"
        '.../casadi/interfaces/sundials/cvodes_interface.cpp:403: CVode returned "CV_FIRST_RHSFUNC_ERR".'
    )
    assert one_line(RuntimeError(cvodes)) == 'F: CVode returned "CV_FIRST_RHSFUNC_ERR".'
    assert one_line(ValueError("first\nsecond")) == "first" and one_line(KeyError()) == "KeyError"


def test_cli_failure_line_is_the_cause(capsys, monkeypatch):
    import sphere_opt.solvers
    from sphere_opt.cli import main

    def ill_posed(*a, **k):
        raise RuntimeError(CASADI_LBX)

    monkeypatch.setattr(sphere_opt.solvers, "solve", ill_posed)
    assert main(["solve", str(STRAIGHT), "--quiet", "--no-figures", "--out", "o"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: collocation: Ill-posed problem detected: LBX[0] <= UBX[0]") and err.count("\n") == 1


@pytest.mark.parametrize("rows", ["x,y\n1,2\n1,2\n1,2\n", "x,y\n0,0\n0.0,0.0\n"])
def test_zero_length_csv_path_refused(tmp_path, rows):
    (tmp_path / "pts.csv").write_text(rows)
    p = tmp_path / "p.yaml"
    p.write_text("kind: optimize\nmodel: {name: full_3d}\nhorizon: {T: 2}\npath: {type: csv, csv: pts.csv}\n")
    with pytest.raises(ConfigError, match="zero length"):
        load_problem(p)


@QUICK
@given(
    st.sampled_from(
        ["horizon.T", "terminal.x", "bounds.tau", "model.params.Rs", "model.params.l", "objective.energy", "initial.v"]
    ),
    st.sampled_from(["1.0e+308", "1e12", "-1.0e+7", "1.0e-300", "1e-9"]),
)
def test_overflow_prone_numbers_refused_naming_the_key(key, text):
    value = f"[-1, {text}]" if key == "bounds.tau" else text
    try:
        load_problem(STRAIGHT, [f"{key}={value}"])
    except ConfigError as exc:
        assert key in str(exc) and "\n" not in str(exc)
        return
    v = float(text)  # accepted: within 1e6, and not a tiny length or horizon
    assert abs(v) <= 1e6 and (key not in ("model.params.Rs", "model.params.l", "horizon.T") or v >= 1e-3)


def _straight():
    problem, _ = load_problem(STRAIGHT)
    return problem


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Horizon(-1), "horizon.T"),
        (lambda: Horizon(float("nan")), "horizon.T"),
        (lambda: Horizon(2, True, 3, 1), "T_min < T_max"),
        (lambda: Bounds((6, -6)), "bounds.tau"),
        (lambda: Bounds((-1, float("inf"))), "bounds.tau.1"),
        (lambda: Bounds(power=-1.0), "bounds.power"),
        (lambda: Bounds(angles={"alpha": (1, 0)}), "bounds.angles.alpha"),
        (lambda: Objective(energy=float("nan")), "objective.energy"),
    ],
)
def test_value_types_validate_themselves(make, match):
    with pytest.raises(ConfigError, match=match):
        make()


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"x0": [0.0, 1.0]}, r"x0: expected \d+ numbers"),
        ({"x0": "nan"}, "x0"),
        ({"model": None}, "model: expected a sphere_opt model"),
        ({"terminal": {"nope": 1.0}}, "terminal: unknown quantity 'nope'"),
        ({"initial": {"v": float("nan")}}, "initial.v: must be a finite number"),
        ({"terminal": {"x": 1e308}}, r"terminal.x: must be within"),
        ({"horizon": 5.0}, "horizon: expected a Horizon"),
    ],
)
def test_problem_validates_itself(changes, match):
    import dataclasses

    problem = _straight()
    if changes.get("x0") == "nan":
        changes = {"x0": problem.x0 * float("nan")}
    with pytest.raises(ConfigError, match=match):
        dataclasses.replace(problem, **changes)
    assert issubclass(ConfigError, ValueError)


def test_problem_x0_list_becomes_an_array():
    import dataclasses

    problem = _straight()
    q = dataclasses.replace(problem, x0=list(problem.x0))
    assert isinstance(q.x0, np.ndarray) and q.x0.shape == problem.x0.shape

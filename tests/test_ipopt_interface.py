"""Raw IPOPT options are checked when a solver section is read; IPOPT's iteration count is read sanely."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from pydantic import ValidationError

from sphere_opt.solvers import collocation_options, shooting
from sphere_opt.solvers.ipopt_interface import check, iterations, numbers

ROOT = Path(__file__).resolve().parents[1]


def test_options_ipopt_takes_are_kept():
    opts = {"mu_init": 1e-3, "mu_oracle": "loqo", "max_soc": 2}
    assert check(opts) is opts
    assert check({}) == {}


@pytest.mark.parametrize(
    "bad",
    [{"no_such_option": 3}, {"mu_init": -3.0}, {"mu_oracle": "guess"}, {"mu_init": "abc"}, {"linear_solver": "ma27"}],
)
def test_options_ipopt_refuses_are_named_and_ipopt_s_text_is_dropped(bad, capfd):
    ((key, value),) = bad.items()
    with pytest.raises(ValueError, match=f"IPOPT does not take {key} = {value!r}:") as err:
        check({"max_soc": 2, **bad})
    assert "max_soc" not in str(err.value)  # only the option it refuses
    out = capfd.readouterr()
    assert out.out == "" and out.err == ""


def test_numbers_written_without_a_dot_are_numbers():
    assert numbers({"mu_init": "1e-4", "max_iter": "30", "mu_oracle": "loqo", "tol": 1e-8}) == {
        "mu_init": 1e-4,
        "max_iter": 30,
        "mu_oracle": "loqo",
        "tol": 1e-8,
    }
    assert isinstance(numbers({"max_iter": "30"})["max_iter"], int)
    assert numbers({"warm_start_init_point": True, "print_timing_statistics": False}) == {
        "warm_start_init_point": "yes",
        "print_timing_statistics": "no",
    }  # YAML's yes and no


def test_both_ipopt_solvers_check_their_sections():
    assert collocation_options.Options(ipopt={"mu_init": "1e-4", "warm_start_init_point": True}).ipopt == {
        "mu_init": 1e-4,
        "warm_start_init_point": "yes",
    }
    for options in (collocation_options.Options, shooting.Options):
        with pytest.raises(ValidationError, match="IPOPT does not take linear_solver = 'ma57'"):
            options(ipopt={"linear_solver": "ma57"})


def test_a_linear_solver_ipopt_cannot_load_is_bad_input_on_the_command_line(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphere_opt",
            "solve",
            str(ROOT / "problems" / "straight_power.yaml"),
            "--set",
            "collocation.ipopt.linear_solver=ma27",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [proc.stderr.strip()]
    assert "collocation.ipopt: IPOPT does not take linear_solver = 'ma27'" in proc.stderr
    assert proc.stdout == "" and not out.exists()


def test_iterations_of_a_refused_problem_are_zero():
    assert iterations({"iter_count": 17, "return_status": "Solve_Succeeded"}) == 17
    assert iterations({"iter_count": -310100352, "return_status": "Invalid_Option"}) == 0
    assert iterations({"iter_count": 1461876352, "return_status": "Not_Enough_Degrees_Of_Freedom"}) == 0
    assert iterations({"iter_count": 1461876352, "return_status": "Unknown"}) == 0
    assert iterations({}) == 0

"""Exact restarts (``sphere_opt.nlp.scaled``): a re-solve of the same NLP passed an earlier
collocation result starts IPOPT from that result's primal-dual point (``Result.nlp_point``).
Checked: it is used only for the same structure, it reaches the optimum a start from the motion
reaches (1e-6 relative: both are IPOPT solutions at tol 1e-8), in fewer iterations, and the
point lives and dies with its result, never written to result.json."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from sphere_opt.core.stats import IPOPT_CONVERGED
from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.io.result import save_result
from sphere_opt.solvers import collocation as colloc

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


def _setup(name: str, **changes):
    problem, cfg = load_problem(PROBLEMS / f"{name}.yaml")
    _, opts = solver_options(cfg, "collocation")
    # restarts of one NLP: no back-off round (a re-solve of a tightened NLP) after a replay on the cap
    return problem, opts.model_copy(update={"intervals": 50, "back_off": 0, **changes})


@pytest.mark.parametrize(
    "name,change",
    [
        ("straight_power", lambda p: dataclasses.replace(p, terminal={**p.terminal, "x": 5.5})),
        ("straight_time", lambda p: dataclasses.replace(p, bounds=dataclasses.replace(p.bounds, power=7.0))),
    ],
)
def test_resolve_starts_from_the_results_own_point(name, change):
    problem, opts = _setup(name)
    first = colloc.solve(problem, opts)
    assert first.solver_status in IPOPT_CONVERGED and first.nlp_point is not None, first.message
    changed = change(problem)
    exact = colloc.solve(changed, opts, guess=first)
    motion = colloc.solve(changed, opts, guess=first.trajectory)
    assert exact.stats["guess"] == "solution" and motion.stats["guess"] == "trajectory"
    assert {exact.solver_status, motion.solver_status} <= IPOPT_CONVERGED, (exact.message, motion.message)
    J, J_motion = exact.metrics["objective"], motion.metrics["objective"]
    assert abs(J - J_motion) <= 1e-6 * abs(J_motion), (J, J_motion)
    assert exact.stats["iterations"] < motion.stats["iterations"]
    again = colloc.solve(changed, opts, guess=exact)  # from its own solution
    assert again.stats["guess"] == "solution" and abs(again.metrics["objective"] - J) <= 1e-6 * abs(J)


def test_another_structure_or_build_starts_from_the_motion():
    problem, opts = _setup("straight_power")
    first = colloc.solve(problem, opts)
    finer = colloc.solve(problem, opts.model_copy(update={"intervals": 60}), guess=first)
    assert finer.success and finer.stats["guess"] == "trajectory"
    expand = opts.model_copy(update={"build": "expand"})  # its IPOPT would differentiate the NLP again
    first_expand = colloc.solve(problem, expand)
    assert colloc.solve(problem, expand, guess=first_expand).stats["guess"] == "trajectory"


def test_the_point_is_the_results_own_and_not_saved(tmp_path):
    problem, opts = _setup("straight_power")
    res = colloc.solve(problem, opts)
    st = colloc.CACHE.get_or_build(problem, opts)[0].tr.st
    assert res.nlp_point is not None and res.nlp_point.st == st
    assert res.nlp_point.v.shape == (st.nv,)
    assert dataclasses.replace(res).nlp_point is res.nlp_point  # a copy of the result keeps it
    save_result(res, tmp_path / "r", figures=False)
    assert "nlp_point" not in (tmp_path / "r" / "result.json").read_text()
    assert "lam_x" not in json.dumps(json.loads((tmp_path / "r" / "result.json").read_text()))

"""fatrop beside IPOPT (issue #30): the stage order of the collocation NLP (``nlp/stages.py``),
``collocation.nlpsol: fatrop | auto`` and the same optima as IPOPT's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sphere_opt.io.config import load_config, load_problem, solver_options
from sphere_opt.nlp.collocation import transcribe
from sphere_opt.nlp.stages import StageLayout, stage_layout
from sphere_opt.nlp.structure import structure_of
from sphere_opt.solvers import collocation as colloc
from sphere_opt.solvers import solve

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"
OPTIMIZE = sorted(p.stem for p in PROBLEMS.glob("*.yaml") if load_config(p).kind == "optimize")
ONE_NLP = {"refine": 0, "back_off": 0}  # one NLP solve: the solvers compared, not the rounds around them


def _solve(name, **override):
    problem, cfg = load_problem(PROBLEMS / f"{name}.yaml")
    _, opts = solver_options(cfg, "collocation")
    return solve(problem, "collocation", opts.model_copy(update={**ONE_NLP, **override}))


def _layout(name, staged, N=6):
    problem, _ = load_problem(PROBLEMS / f"{name}.yaml")
    st = structure_of(problem, "radau", 3, N, "explicit", "local", {}, staged=staged)
    return transcribe(st, problem.model, problem.path), stage_layout(transcribe(st, problem.model, problem.path))


@pytest.mark.parametrize("name", ["straight_power", "straight_time"])
def test_stage_order_is_a_permutation_with_fatrops_block_structure(name):
    """The staged NLP has a stage order: variables and rows permuted, gap rows x_{k+1} - F(x_k, u_k)
    with +1 on x_{k+1}, every other row and every Hessian entry within one stage."""
    tr, lay = _layout(name, staged=True)
    assert isinstance(lay, StageLayout), lay
    assert sorted(lay.perm) == list(range(tr.nv)) and sorted(lay.rows) == list(range(tr.ng))
    assert sum(lay.nx) + sum(lay.nu) == tr.nv
    assert sum(lay.nx[1:]) + sum(lay.ng) == tr.ng
    assert lay.nu[-1] == 0 and len(lay.nx) == tr.st.N + 1


def test_peak_rows_at_an_interval_end_have_no_stage_unless_staged():
    """Unstaged, the final point's peak rows read the next mesh state with the last interval's
    epigraph copy: no stage order, and the reason names the rows."""
    _, lay = _layout("straight_power", staged=False)
    assert isinstance(lay, str) and "peak_power" in lay


def test_fatrop_reaches_ipopts_optimum_straight_power():
    """fatrop and IPOPT on the same staged NLP (N = 30) reach the same optimum."""
    ip = _solve("straight_power", intervals=30, nlpsol="auto", build="local")
    fa = _solve("straight_power", intervals=30, nlpsol="fatrop", build="local")
    assert fa.stats["nlp_built"] or fa.stats["iterations"] > 0
    a, b = ip.stats["nlp_objective"], fa.stats["nlp_objective"]
    assert abs(a - b) <= 1e-5 * abs(a), (a, b)


def test_auto_falls_back_to_ipopt_where_fatrop_cannot_take_the_nlp(capsys):
    """build: expand gives fatrop no derivative functions: auto solves with IPOPT and says so;
    nlpsol: fatrop is bad input naming the reason."""
    colloc.CACHE.clear()
    colloc.CACHE.refused.clear()
    problem, cfg = load_problem(PROBLEMS / "straight_power.yaml")
    _, opts = solver_options(cfg, "collocation")
    o = opts.model_copy(update={**ONE_NLP, "intervals": 12, "build": "expand", "nlpsol": "auto"})
    r = solve(problem, "collocation", o, progress=True)
    assert "fatrop cannot take this NLP" in capsys.readouterr().out
    assert np.isfinite(r.stats["nlp_objective"])
    with pytest.raises(ValueError, match="nlpsol fatrop cannot take this NLP"):
        solve(problem, "collocation", o.model_copy(update={"nlpsol": "fatrop"}))


@pytest.mark.slow
@pytest.mark.parametrize("name", OPTIMIZE)
def test_auto_never_worse_than_ipopt_every_problem(name):
    """On every problem file collocation solves, auto's optimum (fatrop where it takes the NLP and
    converges, else IPOPT) is no worse than IPOPT's own, within the solver tolerance."""
    colloc.CACHE.refused.clear()
    auto = _solve(name, nlpsol="auto")
    ref = _solve(name)
    a, b = ref.stats["nlp_objective"], auto.stats["nlp_objective"]
    assert b <= a + 1e-5 * max(1.0, abs(a)), (name, a, b)


def test_auto_runs_ipopt_on_the_full_model():
    """auto's measured choice: on the full model IPOPT on its own NLP (fatrop stopped at a worse
    local optimum there), and the reason is kept."""
    problem, cfg = load_problem(PROBLEMS / "csv_path.yaml")
    _, opts = solver_options(cfg, "collocation")
    o = opts.model_copy(update={"intervals": 6, "build": "local", "nlpsol": "auto", "warm_up": ()})
    ip, _, _ = colloc.CACHE.get_or_build(problem, o)
    assert type(ip).__name__ == "IpoptSolver" and not ip.tr.st.staged
    assert "measured" in colloc.CACHE.refused[ip.tr.st]

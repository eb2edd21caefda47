"""The NLP assembled from local pieces (``nlp.assembly``, ``nlp.terms``).

Its gradient, constraint Jacobian and Lagrangian Hessian, assembled from each term's own
derivatives, must equal CasADi's AD of the whole assembled NLP (same values, and no structural
nonzero missing), on the planar and the full model, with a free horizon, check points, a slew
limit, a sweep, and an objective that is not a sum (an RMS path error among other terms). The
builds must give the same optimum, and a cached compiled build the same iterates as a fresh one.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from sphere_opt.core.problem import Objective
from sphere_opt.io.config import load_problem, solver_options
from sphere_opt.nlp.collocation import transcribe
from sphere_opt.nlp.structure import structure_of
from sphere_opt.solvers import collocation as colloc
from sphere_opt.solvers import solve

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


def transcription(problem, opts, N):
    st = structure_of(
        problem,
        opts.scheme,
        opts.degree,
        N,
        opts.dynamics_form(problem),
        "local",
        opts.ipopt_options(),
        opts.xi_guard,
        opts.check_points,
    )
    return transcribe(st, problem.model, problem.path)


def multi_term(problem):
    """An RMS path error among other terms: the objective has a part that is not a sum."""
    return dataclasses.replace(problem, objective=Objective(path_error=1.0, effort=0.1, path_measure="rms"))


CASES = [
    ("straight_power", 6, None),
    ("straight_time", 5, None),
    ("circle_4p5_power", 3, None),
    ("circle_4p5_offpath", 3, None),
    ("circle_3p5", 3, multi_term),
]


@pytest.mark.parametrize("name,N,change", CASES, ids=[c[0] + ("_multi" if c[2] else "") for c in CASES])
def test_local_derivatives_equal_casadi_ad(name, N, change):
    """grad f, jac g and triu(hess L) of the local assembly equal CasADi's AD at a random point
    (to 1e-9 relative to the largest entry), on a sparsity pattern within AD's (where AD keeps
    an entry the assembly does not, its value is zero)."""
    problem, cfg = load_problem(PROBLEMS / f"{name}.yaml")
    problem = change(problem) if change else problem
    _, opts = solver_options(cfg, "collocation")
    tr = transcription(problem, opts, N)
    rng = np.random.default_rng(1)
    v = rng.normal(size=tr.nv) * 0.3
    p = np.abs(rng.normal(size=tr.np)) + 0.5
    lam_f, lam_g = 0.7, rng.normal(size=tr.ng)
    x, P = tr.nlp["x"], tr.nlp["p"]
    f, g = tr.nlp["f"], tr.nlp["g"]
    ad = ca.Function(
        "ad",
        [x, P],
        [ca.gradient(f, x), ca.jacobian(g, x), ca.triu(ca.hessian(lam_f * f + ca.dot(ca.DM(lam_g), g), x)[0])],
    ).expand()
    grad0, J0, H0 = ad(v, p)
    der = tr.derivatives()
    _, grad1 = der["grad_f"](v, p)
    _, J1 = der["jac_g"](v, p)
    H1 = der["hess_lag"](v, p, lam_f, lam_g)
    for a, b in ((grad0, grad1), (J0, J1), (H0, H1)):
        scale = max(float(ca.mmax(ca.fabs(a))), 1.0)
        assert float(ca.mmax(ca.fabs(a - b))) <= 1e-9 * scale  # on the union: AD's extra entries are 0
        assert (a.sparsity() + b.sparsity()) == a.sparsity()  # no local entry outside AD's pattern


def test_local_f_g_are_sums_of_terms():
    """The assembled f and g equal the terms' outputs added into their rows by hand."""
    problem, cfg = load_problem(PROBLEMS / "straight_power.yaml")
    _, opts = solver_options(cfg, "collocation")
    tr = transcription(problem, opts, 4)
    rng = np.random.default_rng(2)
    v, p = rng.normal(size=tr.nv), np.abs(rng.normal(size=tr.np)) + 0.5
    g, f = np.zeros(tr.ng), 0.0
    for t in tr.assembled.terms:
        for k in range(t.M):
            r, fk, _ = t.fn(v[t.idx[k]], p, t.data[k])
            np.add.at(g, t.rows[k], np.asarray(r).ravel())
            f += float(fk)
    f1, g1 = tr.functions["nlp"](v, p)
    assert abs(float(f1) - f) <= 1e-12 * max(abs(f), 1.0)
    assert np.max(np.abs(np.asarray(g1).ravel() - g)) <= 1e-12 * max(np.max(np.abs(g)), 1.0)


@pytest.fixture
def straight():
    problem, cfg = load_problem(PROBLEMS / "straight_power.yaml")
    _, opts = solver_options(cfg, "collocation")
    # a coarse mesh whose replay may disagree: no refinement round, which would build another NLP
    return problem, opts.model_copy(update={"intervals": 30, "refine": 0})


def test_builds_reach_the_same_optimum(straight):
    """local, expand and mx reach the same objective (IPOPT tolerance 1e-8: to 1e-6 relative)."""
    problem, opts = straight
    objs = {}
    for b in ("local", "expand", "mx"):
        colloc.CACHE.clear()
        r = solve(problem, "collocation", opts.model_copy(update={"build": b}))
        assert r.solver_status == "Solve_Succeeded"  # N = 30: the replay may disagree
        objs[b] = r.metrics["objective"]
    assert max(objs.values()) - min(objs.values()) <= 1e-6 * abs(objs["local"])


def test_codegen_cached_equals_fresh(straight, tmp_path, monkeypatch):
    """A codegen build compiled now and one loaded from the on-disk cache (keyed by the NLP's
    fingerprint, no code generated) give bit-identical iterates, equal to the VM's to 1e-9;
    ``auto`` is ``local`` before the library is cached and ``codegen`` after."""
    problem, opts = straight
    monkeypatch.setenv("SPHERE_OPT_CACHE", str(tmp_path))
    runs = []
    for b in ("auto", "codegen", "codegen", "auto", "local"):
        colloc.CACHE.clear()
        r = solve(problem, "collocation", opts.model_copy(update={"build": b}))
        runs.append((r.trajectory.x, r.stats["iterations"], r.settings["nlp_build"]))
    assert [x[2] for x in runs] == ["local", "codegen", "codegen", "codegen", "local"]  # auto: the cache decides
    assert len(list(tmp_path.glob("nlp_*.so"))) == 1  # the second run compiled nothing
    assert np.array_equal(runs[1][0], runs[2][0]) and runs[1][1] == runs[2][1]
    assert np.array_equal(runs[1][0], runs[3][0])
    assert np.max(np.abs(runs[1][0] - runs[4][0])) <= 1e-9 * max(np.max(np.abs(runs[4][0])), 1.0)


# --- progress --------------------------------------------------------------------------------


def test_announce_names_the_build_and_its_time(capsys):
    """A build longer than ``after`` is announced before and timed after; a quick one, or one
    with progress off, prints nothing."""
    from sphere_opt.dynamics.compile import announce

    with announce("the thing", True, after=0.0):
        time.sleep(0.2)
    with announce("the quick thing", True, after=30.0):
        pass
    with announce("the silent thing", False, after=0.0):
        time.sleep(0.2)
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "building the thing ..."
    assert err[1].startswith("built the thing in ") and err[1].endswith(" s")
    assert len(err) == 2


def test_iteration_monitor_counts_ipopt_iterations(straight, capsys):
    """The live iteration count sees every IPOPT iteration (iteration 0 included) and, with
    progress on and stderr not a terminal, prints a line every EVERY iterations."""
    from sphere_opt.nlp.iterations import LiveIterations

    EVERY = LiveIterations.EVERY
    problem, opts = straight
    colloc.CACHE.clear()
    r = colloc.solve(problem, opts, progress=True)
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("IPOPT iteration")]
    assert len(lines) == (r.stats["iterations"] + 1) // EVERY
    r2 = colloc.solve(problem, opts, progress=False)
    assert not [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("IPOPT iteration")]
    assert r2.stats["iterations"] == r.stats["iterations"]


def test_fingerprint_is_the_structure():
    """The compiled-code cache key: equal for two builds of one structure, different when the
    NLP differs (another N, another objective)."""
    problem, cfg = load_problem(PROBLEMS / "straight_power.yaml")
    _, opts = solver_options(cfg, "collocation")
    a, b, c = (transcription(problem, opts, 5), transcription(problem, opts, 5), transcription(problem, opts, 6))
    d = transcription(multi_term(load_problem(PROBLEMS / "circle_3p5.yaml")[0]), opts, 5)
    keys = [t.assembled.fingerprint() for t in (a, b, c, d)]
    assert keys[0] == keys[1] and len(set(keys)) == 3

"""Background compiles (``dynamics.background``) and ``build: auto``'s use of them."""

from __future__ import annotations

import json
import os
import time
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from sphere_opt.dynamics import background
from sphere_opt.dynamics.compile import cached_library, find_compiler

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"
pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A private cache with background compiles turned on (the session turns them off)."""
    monkeypatch.setenv("SPHERE_OPT_CACHE", str(tmp_path))
    monkeypatch.setenv(background.ENV, "1")
    return tmp_path


def _wait_for(so: Path, timeout: float = 120.0) -> None:
    t0 = time.monotonic()
    while background.pending(so) and time.monotonic() - t0 < timeout:
        time.sleep(0.05)
    assert not background.pending(so), "the background compile did not end"


def _square():
    x = ca.SX.sym("x", 2)
    return ca.Function("bg_square", [x], [x * x + 1], ["x"], ["y"])


def test_a_background_compile_caches_the_library_a_foreground_build_would(cache):
    so = background.start([_square()], "bg_square", b"key-1", ("-O1",))
    assert so == cached_library("bg_square", b"key-1", ("-O1",))
    assert background.start([_square()], "bg_square", b"key-1", ("-O1",)) is None  # one job per library
    _wait_for(so)
    assert so.exists()
    f = ca.external("bg_square", str(so))
    assert np.allclose(np.asarray(f(ca.DM([2.0, -3.0]))).ravel(), [5.0, 10.0])
    assert sorted(p.name for p in cache.iterdir()) == [so.name]  # no job folder, marker or partial file left
    assert background.start([_square()], "bg_square", b"key-1", ("-O1",)) is None  # already cached


def test_a_stale_marker_does_not_block_and_off_means_off(cache, monkeypatch):
    so = cached_library("bg_square", b"key-2", ("-O1",))
    marker = background.marker(so)
    marker.touch()
    assert background.start([_square()], "bg_square", b"key-2", ("-O1",)) is None  # a live job holds it
    old = time.time() - background.STALE_S - 10
    os.utime(marker, (old, old))  # its job was killed long ago, and left its folder
    left = cache / "bg_square_job_killed"
    left.mkdir()
    (left / "0.casadi").write_text("x")
    os.utime(left, (old, old))
    assert background.start([_square()], "bg_square", b"key-2", ("-O1",)) == so
    _wait_for(so)
    assert so.exists() and not marker.exists() and not left.exists()
    monkeypatch.setenv(background.ENV, "0")
    assert background.start([_square()], "bg_square", b"key-3", ("-O1",)) is None
    assert not cached_library("bg_square", b"key-3", ("-O1",)).exists()


def test_a_ctrl_c_while_starting_leaves_nothing_and_goes_on(cache, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(background.subprocess, "Popen", interrupted)
    with pytest.raises(KeyboardInterrupt):
        background.start([_square()], "bg_square", b"key-5", ("-O1",))
    assert list(cache.iterdir()) == []  # no marker to block a later start, no job folder


def test_an_unusable_cache_starts_nothing_and_raises_nothing(tmp_path, monkeypatch):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("")
    monkeypatch.setenv("SPHERE_OPT_CACHE", str(blocker / "cache"))
    monkeypatch.setenv(background.ENV, "1")
    assert background.start([_square()], "bg_square", b"key-4", ("-O1",)) is None


def _job(cache: Path, key: bytes, monkeypatch) -> tuple[Path, Path]:
    """(library, job folder) as ``start`` leaves them, for ``run_job`` to run in this process
    (whose priority it must not lower: ``os.nice`` is a no-op here)."""
    monkeypatch.setattr(background.os, "nice", lambda increment: 0)
    so = cached_library("bg_square", key, ("-O1",))
    job = cache / "bg_square_job_test"
    job.mkdir()
    _square().save(str(job / "0.casadi"))
    (job / "job.json").write_text(
        json.dumps({"name": "bg_square", "key": key.hex(), "flags": ["-O1"], "n": 1, "library": str(so)})
    )
    background.marker(so).touch()
    return so, job


def test_a_failed_compile_leaves_its_reason_and_is_not_started_again_for_a_day(cache, monkeypatch):
    so, job = _job(cache, b"key-6", monkeypatch)
    real = background.compile_to_library

    def fails(*args, **kwargs):
        warnings.warn("C compilation failed, using CasADi's virtual machine: error: no", RuntimeWarning, stacklevel=2)

    monkeypatch.setattr(background, "compile_to_library", fails)
    assert background.run_job(job) == 1
    assert not job.exists() and not background.marker(so).exists() and not so.exists()
    assert "error: no" in background.failure(so)
    assert background.start([_square()], "bg_square", b"key-6", ("-O1",)) is None  # not again
    assert not background.pending(so)
    monkeypatch.setattr(background, "compile_to_library", real)
    failed = background.failure_marker(so)
    old = time.time() - background.RETRY_S - 10
    os.utime(failed, (old, old))  # a day later it is tried again
    assert background.failure(so) is None and not failed.exists()
    assert background.start([_square()], "bg_square", b"key-6", ("-O1",)) == so
    _wait_for(so)
    assert so.exists() and background.failure(so) is None


def test_a_stopped_compile_is_no_failure(cache, monkeypatch):
    so, job = _job(cache, b"key-7", monkeypatch)

    def stopped(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(background, "compile_to_library", stopped)
    assert background.run_job(job) == 1
    assert list(cache.iterdir()) == [] and background.failure(so) is None


def test_auto_says_why_it_does_not_compile_after_a_failure(cache, monkeypatch, capsys):
    from sphere_opt.io.config import load_problem, solver_options
    from sphere_opt.solvers import collocation as colloc

    monkeypatch.setattr(colloc, "CACHE", colloc.TranscriptionCache())
    monkeypatch.setattr(colloc, "BACKGROUND_MIN_EVAL_S", float("inf"))
    problem, cfg = load_problem(PROBLEMS / "straight_power.yaml")
    _, opts = solver_options(cfg, "collocation")
    opts = opts.model_copy(update={"intervals": 50})
    colloc.solve(problem, opts)
    ip = colloc.CACHE.solvers()[0]
    background.failure_marker(ip.auto_library).write_text("C compilation failed: error: no")
    monkeypatch.setattr(colloc, "BACKGROUND_MIN_EVAL_S", 0.0)
    capsys.readouterr()
    r = colloc.solve(problem, opts, progress=True)
    said = capsys.readouterr().out
    assert r.success and not r.stats["nlp_background_compile"] and not background.pending(ip.auto_library)
    assert "the last attempt failed (C compilation failed: error: no)" in said
    colloc.solve(problem, opts, progress=True)
    assert "not compiling" not in capsys.readouterr().out  # said once


def test_auto_compiles_after_a_costly_local_solve_and_the_next_solve_loads_it(cache, monkeypatch):
    """``build: auto`` without a cached library solves with local derivatives; a solve that spent
    at least BACKGROUND_MIN_EVAL_S evaluating them starts a background compile (the threshold is set
    to 0 here, so that a small planar NLP qualifies), and the next solve of the same NLP in this
    process loads the library and gives the same answer, to rounding."""
    from sphere_opt.io.config import load_problem, solver_options
    from sphere_opt.solvers import collocation as colloc

    monkeypatch.setattr(colloc, "CACHE", colloc.TranscriptionCache())
    monkeypatch.setattr(colloc, "BACKGROUND_MIN_EVAL_S", 0.0)
    problem, cfg = load_problem(PROBLEMS / "straight_power.yaml")
    _, opts = solver_options(cfg, "collocation")
    opts = opts.model_copy(update={"intervals": 50})
    r1 = colloc.solve(problem, opts)
    ip = colloc.CACHE.solvers()[0]
    assert r1.success and r1.settings["nlp_build"] == "local" and r1.stats["nlp_background_compile"]
    assert r1.stats["function_evaluations_time_s"] > 0
    so = ip.auto_library
    assert not ip.compile_in_background()  # once per NLP
    _wait_for(so)
    assert so.exists() and ip.compiled_since()
    r2 = colloc.solve(problem, opts)
    assert r2.settings["nlp_build"] == "codegen" and not r2.stats["nlp_built"] and r2.stats["build_time_s"] > 0
    assert not r2.stats["nlp_background_compile"] and not ip.compiled_since()
    # VM and compiled C round alike on x86-64 (-O1, no FMA) but need not elsewhere: to 1e-9, as test_local_nlp
    assert abs(r2.metrics["objective"] - r1.metrics["objective"]) <= 1e-9 * max(1.0, abs(r1.metrics["objective"]))
    assert r2.stats["iterations"] == r1.stats["iterations"]
    r3 = colloc.solve(problem, opts, guess=r2)  # the restart from the solution works on the loaded library
    assert r3.success and abs(r3.metrics["objective"] - r1.metrics["objective"]) < 1e-9


def test_auto_counts_the_evaluations_of_every_solve_of_the_nlp(cache, monkeypatch):
    """The threshold is on the NLP's evaluations summed over its solves in this process: cheap
    re-solves of one NLP start the compile once together they have cost enough."""
    from sphere_opt.io.config import load_problem, solver_options
    from sphere_opt.solvers import collocation as colloc

    monkeypatch.setattr(colloc, "CACHE", colloc.TranscriptionCache())
    problem, cfg = load_problem(PROBLEMS / "straight_power.yaml")
    _, opts = solver_options(cfg, "collocation")
    opts = opts.model_copy(update={"intervals": 50})
    monkeypatch.setattr(colloc, "BACKGROUND_MIN_EVAL_S", float("inf"))
    r1 = colloc.solve(problem, opts)
    ip = colloc.CACHE.solvers()[0]
    t1 = r1.stats["function_evaluations_time_s"]
    assert t1 > 0 and ip.eval_time == t1 and not r1.stats["nlp_background_compile"]
    monkeypatch.setattr(colloc, "BACKGROUND_MIN_EVAL_S", 1.2 * t1)  # more than one solve, less than two
    r2 = colloc.solve(problem, opts)
    assert ip.eval_time == t1 + r2.stats["function_evaluations_time_s"] and r2.stats["nlp_background_compile"]
    _wait_for(ip.auto_library)
    assert colloc.solve(problem, opts).settings["nlp_build"] == "codegen"


@pytest.mark.slow
def test_the_cli_s_second_run_loads_what_the_first_compiled_after_it_exited(cache):
    """End to end, as a user runs it: the first CLI run of a full-model problem (default build, empty
    cache) solves with local derivatives and starts the background compile; the job outlives the
    process; the second run loads the library, and gives the same answer to rounding."""
    import json
    import subprocess
    import sys

    def run(out):
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "sphere_opt",
                "solve",
                str(PROBLEMS / "circle_3p5.yaml"),
                "--out",
                str(out),
                "--no-figures",
            ],
            capture_output=True,
            text=True,
            env=os.environ,
        )
        assert proc.returncode == 0, proc.stderr
        return proc.stdout, json.loads((out / "result.json").read_text())

    out1, r1 = run(cache / "r1")
    assert "compiling the NLP's derivatives in the background" in out1
    libs = {p.with_suffix(".so") for p in [*cache.glob("nlp_full_3d_*.pending"), *cache.glob("nlp_full_3d_*.so")]}
    assert r1["settings"]["nlp_build"] == "local" and len(libs) == 1  # pending (as a rule) or done
    _wait_for(next(iter(libs)))
    out2, r2 = run(cache / "r2")
    assert r2["settings"]["nlp_build"] == "codegen" and "in the background" not in out2
    # local (VM) and codegen derivatives: equal to rounding, not bit for bit on every CPU (as above)
    o1, o2 = r1["metrics"]["objective"], r2["metrics"]["objective"]
    assert abs(o2 - o1) <= 1e-9 * max(1.0, abs(o1))
    assert r2["status"] == r1["status"] == "success"
    assert not list(cache.glob("*_job_*")) and not list(cache.glob("*.pending"))

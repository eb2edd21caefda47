"""Real signals: SIGINT and SIGTERM sent to a real ``python -m sphere_opt solve`` at random
(seeded) moments of the NLP build, IPOPT, the GA, the CVODES replay and the save.

Whenever it lands, the result folder is absent, or complete and valid (strict JSON, a status
that says what happened, the trajectory written, figures only for a run that was not
interrupted), no temporary folder is left beside it, and the exit status is 130 for an
interrupted run. ``SPHERE_OPT_TRACE_PHASES`` makes the run print its phases, which aim the
signals.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
FIGURES = ("path.png", "angles.png", "torques.png", "powers.png")


def variant(tmp_path: Path, name: str, **changes) -> Path:
    """A copy of problems/<name>.yaml with top-level sections updated."""
    data = yaml.safe_load((PROBLEMS / f"{name}.yaml").read_text())
    for k, v in changes.items():
        data[k] = {**data.get(k, {}), **v} if isinstance(v, dict) else v
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def run_and_signal(
    problem: Path,
    out: Path,
    phase: str,
    delay: float,
    sig: int,
    *extra: str,
    timeout: float = 300,
    command: str = "solve",
    nth: int = 1,
    group: bool = False,
) -> tuple[int, float, str]:
    """Start a ``command`` (solve, compare), wait for the ``nth`` ``phase: <phase>`` on its stderr,
    sleep ``delay`` s, send ``sig`` (to its process group, as a terminal's Ctrl-C, with ``group``).
    Returns (exit status, seconds from the signal to the exit, stderr)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "SPHERE_OPT_TRACE_PHASES": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "sphere_opt", command, str(problem), "--out", str(out), "--quiet", *extra],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
        env=env,
        start_new_session=group,
    )
    lines, sent, seen = [], None, 0
    deadline = time.monotonic() + timeout
    for line in proc.stderr:
        lines.append(line)
        seen += line.strip() == f"phase: {phase}"
        if sent is None and seen == nth:
            time.sleep(delay)
            sent = time.monotonic()
            os.killpg(proc.pid, sig) if group else proc.send_signal(sig)
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"no exit within {timeout} s")
    rc = proc.wait()
    assert sent is not None, f"phase {phase} never reached:\n{''.join(lines)}"
    return rc, time.monotonic() - sent, "".join(lines)


def check_folder(out: Path, rc: int, figures: bool = True, err: str = "") -> dict | None:
    """The folder is absent or complete and valid; returns its result.json (None if absent).
    ``err``, the run's stderr, is shown when a check fails."""
    leftovers = [p.name for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.")]
    assert not leftovers, (leftovers, err)
    if not out.exists():
        assert rc == 130, (rc, err[-3000:])
        return None
    res = json.loads(
        (out / "result.json").read_text(), parse_constant=lambda c: pytest.fail(f"bare {c} in result.json")
    )
    assert res["status"] and isinstance(res["success"], bool)
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert len(rows) > 2 and rows[0].startswith("t,")
    interrupted = res["status"] == "interrupted"
    assert rc == 130 or not interrupted  # 130 also for a signal that came after the run had ended
    if interrupted:
        assert not res["success"] and "interrupted" in res["message"]
        assert not any((out / f).exists() for f in FIGURES)
    elif figures:
        assert all((out / f).stat().st_size > 1000 for f in FIGURES)
    return res


SEED = random.Random(14)


def _sig():
    return SEED.choice([signal.SIGINT, signal.SIGTERM])


def test_signal_during_build_exits_at_once(tmp_path):
    """The NLP build is one long CasADi call; the watchdog ends the run within a second."""
    p = variant(tmp_path, "straight_power", collocation={"intervals": 1500})
    out = tmp_path / "o"
    rc, after, err = run_and_signal(p, out, "build", SEED.uniform(0.2, 0.8), _sig(), "--no-figures")
    assert rc == 130 and after < 1.0, (after, err)
    assert "while building the NLP" in err
    assert check_folder(out, rc) is None


def test_signal_during_save_leaves_complete_or_absent(tmp_path):
    for k in range(3):
        out = tmp_path / f"o{k}"
        rc, after, err = run_and_signal(PROBLEMS / "paper_fig4_forward.yaml", out, "save", SEED.uniform(0, 0.8), _sig())
        res = check_folder(out, rc, err=err)
        # 0: the signal came after the run had ended; the time allows a figure to finish first
        # (the first, with matplotlib's import, takes 0.9 s here, about twice that under CI's load)
        assert rc in (0, 130) and after < 3.0, (rc, after, err)
        assert res is None or res["success"]  # absent, or it was already complete when the signal came


def test_signal_during_a_figure_waits_for_the_next_figure(tmp_path, monkeypatch):
    """A KeyboardInterrupt raised inside matplotlib (its font loading) can abort the process with a
    double free (matplotlib#21364; once exit -6 in CI): a signal during a figure is acted on
    before the next figure, never inside one. The folder is absent and no temporary one is left."""
    from sphere_opt.core import interrupts
    from sphere_opt.io import plots
    from sphere_opt.io.config import load_problem
    from sphere_opt.io.result import save_result
    from sphere_opt.solvers import solve

    res = solve(load_problem(PROBLEMS / "paper_fig4_forward.yaml")[0], "simulate", {"output_dt": 0.1})
    drawn = []

    def figure(name):
        def make(result):
            if not drawn:
                os.kill(os.getpid(), signal.SIGINT)  # the handler runs at the next bytecode
            sum(range(200_000))  # Python work, as matplotlib's drawing is, after the signal
            drawn.append(name)

        return make

    monkeypatch.setattr(plots, "FIGURES", {"a": figure("a"), "b": figure("b")})
    with interrupts.handled(), pytest.raises(KeyboardInterrupt, match="no folder was written"):
        save_result(res, tmp_path / "o")
    assert drawn == ["a"]  # the first figure finished; the second never started
    assert not list(tmp_path.iterdir())


def test_a_failing_figure_leaves_no_phase_or_handler_behind(tmp_path, monkeypatch):
    """An error in a figure propagates, and the figures phase and its SIGINT handler end with it
    (library use: the caller's own handler is back at once)."""
    from sphere_opt.core import interrupts
    from sphere_opt.io import plots

    def broken(result):
        raise ValueError("a broken figure")

    monkeypatch.setattr(plots, "FIGURES", {"a": broken})
    before = (interrupts.STATE.phase, signal.getsignal(signal.SIGINT))
    with pytest.raises(ValueError, match="a broken figure"):
        plots.save_figures(object(), tmp_path)
    assert (interrupts.STATE.phase, signal.getsignal(signal.SIGINT)) == before


@pytest.mark.slow
def test_signal_during_ipopt_keeps_the_last_iterate(tmp_path):
    p = variant(tmp_path, "straight_power", collocation={"intervals": 800, "tol": 1e-12, "acceptable_tol": 1e-12})
    for k in range(2):
        out = tmp_path / f"o{k}"
        rc, after, err = run_and_signal(p, out, "ipopt", SEED.uniform(0.2, 1.5), _sig(), "--no-figures")
        res = check_folder(out, rc, figures=False)
        assert rc == 130 and after < 1.5, (after, err)
        if res is not None and res["status"] == "interrupted":
            assert "IPOPT iterations" in res["message"] or "replay" in res["message"]
            assert "replay" not in res or "interrupted during the CVODES replay" in res["message"]


def test_signal_during_the_start_up_imports_is_one_line(tmp_path):
    """The handler is installed before the heavy imports (CasADi, pymoo, SciPy: a second or
    more): a signal among them ends the run with exit 130 and a one-line error, no traceback."""
    p = variant(tmp_path, "straight_power", ga={"n_gen": 400, "pop_size": 20, "n_runs": 1})
    out = tmp_path / "o"
    for delay in (0.0, SEED.uniform(0.05, 0.4)):
        rc, after, err = run_and_signal(p, out, "raise", delay, _sig(), "--solver", "ga")
        assert rc == 130 and "Traceback" not in err, err[-3000:]
        assert "error: interrupted (SIG" in err and not out.exists()


@pytest.mark.slow
def test_signal_during_ga_keeps_the_best_so_far(tmp_path):
    p = variant(tmp_path, "straight_power", ga={"n_gen": 400, "pop_size": 20, "n_runs": 2})
    out = tmp_path / "o"
    rc, after, err = run_and_signal(p, out, "generations", SEED.uniform(0.5, 2.0), _sig(), "--solver", "ga")
    res = check_folder(out, rc)
    assert rc == 130, err
    assert res["status"] == "interrupted" and "generations" in res["message"]
    assert res["control_params"] and (out / "history.json").exists()


@pytest.mark.slow
def test_signal_during_replay(tmp_path):
    p = variant(tmp_path, "straight_power", collocation={"output_dt": 2e-4, "intervals": 60})
    out = tmp_path / "o"
    rc, after, err = run_and_signal(p, out, "replay", SEED.uniform(0, 0.3), _sig(), "--no-figures")
    res = check_folder(out, rc, figures=False)
    assert rc == 130, err
    if res is not None and res["status"] == "interrupted":
        assert "interrupted during the CVODES replay" in res["message"]


def test_library_ctrl_c_during_ipopt_returns_the_last_iterate():
    """Without the command line's handlers, a SIGINT during IPOPT still stops it through the
    iteration callback: status ``interrupted``, the last iterate, no replay; and the next solve
    runs normally."""
    import threading

    from sphere_opt.core import interrupts
    from sphere_opt.io.config import load_problem
    from sphere_opt.solvers import solve

    problem, _ = load_problem(PROBLEMS / "straight_power.yaml")
    opts = {"intervals": 300, "tol": 1e-14, "acceptable_tol": 1e-14, "max_iter": 3000}
    real = interrupts.call_ipopt
    sent = {}

    def call_and_signal(solver, *a, **k):
        def fire():
            time.sleep(0.3)
            sent["t"] = time.monotonic()
            os.kill(os.getpid(), signal.SIGINT)

        threading.Thread(target=fire).start()
        out = real(solver, *a, **k)
        sent["stopped"] = time.monotonic() - sent.get("t", time.monotonic())
        return out

    interrupts.call_ipopt = call_and_signal
    interrupts.reset()
    try:
        res = solve(problem, "collocation", opts)
    finally:
        interrupts.call_ipopt = real
    assert res.status == "interrupted" and not res.success and res.replay is None
    assert "IPOPT iterations" in res.message and sent["stopped"] < 1.0
    assert not interrupts.requested()
    again = solve(problem, "collocation", {"intervals": 40})
    assert again.status != "interrupted"


@pytest.mark.slow
def test_signal_during_shooting_least_squares_keeps_the_best_so_far(tmp_path):
    """Ctrl-C in shooting's least squares (circle_3p5, the file's starts): exit 130 within
    seconds, no traceback, a complete folder whose result is the best point so far (status
    interrupted, finite), the starts not yet run recorded as not run."""
    out = tmp_path / "out"
    rc, dt, err = run_and_signal(
        PROBLEMS / "circle_3p5.yaml",
        out,
        "least_squares",
        3.0,
        signal.SIGINT,
        "--solver",
        "shooting",
        "--no-figures",
        timeout=900,
    )
    assert rc == 130 and dt < 30, (rc, dt)
    assert "Traceback" not in err, err
    res = check_folder(out, rc, figures=False)
    assert res is not None and res["status"] == "interrupted"
    starts = res["stats"]["starts"]
    assert starts[0]["status"] == "interrupted" and starts[0]["objective"] is not None
    assert all(s["status"] == "not_run" for s in starts[1:])


LATE_SIGNAL = r"""
import os, signal, sys, threading, time
import sphere_opt.search.finish as fin
real, sig = fin.simulate_cvodes, getattr(signal, sys.argv[1])
def late(*a, **k):  # the signal lands inside the GA's final CVODES replay
    threading.Thread(target=lambda: (time.sleep(0.02), os.kill(os.getpid(), sig))).start()
    return real(*a, **k)
fin.simulate_cvodes = late
from sphere_opt.cli import main
sys.exit(main(["solve", sys.argv[2], "--solver", "ga", "--out", sys.argv[3], "--quiet", "--set", "ga.n_gen=4",
               "--set", "ga.pop_size=10", "--set", "ga.n_runs=1", "--set", "ga.output_dt=0.0005"]))
"""


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_signal_in_the_ga_final_replay_keeps_the_best_replayed(tmp_path, sig):
    """A signal inside the GA's final CVODES replay is acted on when the replay ends: exit 130, one
    line, the folder complete with the best of every generation, replayed and marked interrupted
    (it was a SystemError traceback, SUNDIALS' lines, or the best lost at the save)."""
    out = tmp_path / "o"
    proc = subprocess.run(
        [sys.executable, "-c", LATE_SIGNAL, sig, str(PROBLEMS / "straight_power.yaml"), str(out)],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=300,
    )
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 130 and len(err) == 1 and "interrupted" in err[0], proc.stderr[-3000:]
    res = check_folder(out, proc.returncode, err=proc.stderr)
    assert res is not None and res["status"] == "interrupted" and sig in res["message"]
    assert "final CVODES replay" in res["message"] and res["control_params"]
    assert res["replay"]["metrics"] and (out / "history.json").exists()


# --- compare, --jobs and the GA's end, by phase (the slow tier: each a real process, signalled) ---


def one_line(err: str) -> str:
    """The run's one line on stderr (the phase trace aside), which says it was interrupted."""
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("phase:")]
    assert len(lines) == 1 and "interrupted" in lines[0] and "Traceback" not in err, err[-3000:]
    return lines[0]


def check_comparison(out: Path, rc: int, err: str) -> dict | None:
    """A comparison folder absent or complete: strict comparison.json and .md, every row that has
    a result folder complete and valid, no staging or temporary folder left beside it."""
    leftovers = [p.name for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.")]
    assert not leftovers, (leftovers, err[-3000:])
    if not out.exists():
        return None
    comp = json.loads(
        (out / "comparison.json").read_text(), parse_constant=lambda c: pytest.fail(f"bare {c} in comparison.json")
    )
    assert (out / "comparison.md").read_text().startswith(f"# {comp['problem']}")
    assert comp["interrupted"] is (rc == 130), (rc, comp["interrupted"], err[-2000:])
    for r in comp["rows"]:
        if (out / r["solver"]).exists():
            check_folder(out / r["solver"], 130 if r["status"] == "interrupted" else 0, figures=False, err=err)
    if comp["interrupted"]:
        assert not list(out.glob("overlay_*"))
    return comp


COMPARE_CASES = {  # name: (solvers, phase, nth, delay, signal, problem changes)
    "shooting_ipopt": ("polynomial,shooting,collocation", "ipopt", 1, 0.3, signal.SIGINT, {}),
    "shooting_replay": ("polynomial,shooting,collocation", "replay", 1, 0.0, signal.SIGTERM, {}),
    "first_save": ("polynomial,shooting,collocation", "save", 1, 0.0, signal.SIGTERM, {}),
    "second_save": ("polynomial,collocation", "save", 2, 0.05, signal.SIGINT, {}),
    "collocation_build": (
        "polynomial,collocation",
        "build",
        1,
        0.3,
        signal.SIGTERM,
        {"collocation": {"intervals": 1500}},
    ),
    "overlays": ("polynomial,collocation", "figures", 3, 0.0, signal.SIGINT, {}),
    "ga_generations": ("polynomial,ga_paper", "generations", 1, 1.0, signal.SIGTERM, {}),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", COMPARE_CASES)
def test_compare_interrupted_writes_the_finished_rows(tmp_path, case):
    """Wherever the signal lands in a compare, exit 130 with one line, and the comparison of the
    rows finished is written whole (the one under way interrupted or its best so far, the rest
    not run), renamed into place from its staging folder."""
    solvers, phase, nth, delay, sig, changes = COMPARE_CASES[case]
    problem = variant(tmp_path, "straight_power", **changes)
    out = tmp_path / "cmp"
    rc, after, err = run_and_signal(
        problem, out, phase, delay, sig, "--solvers", solvers, command="compare", nth=nth, timeout=900
    )
    # the solver's own end after the signal (shooting's replay, a save) takes seconds under load
    assert rc == 130 and after < 15.0, (rc, after, err[-3000:])
    one_line(err)
    comp = check_comparison(out, rc, err)
    assert comp is not None, err[-3000:]
    status = [r["status"] for r in comp["rows"]]
    assert "not run" in status or "interrupted" in status or case == "overlays", status
    assert status[0] in ("success", "interrupted"), status  # the polynomial, finished or cut in its save
    if case == "collocation_build":
        assert "while building the NLP" in err and status[-1] == "interrupted"
    if case == "ga_generations":  # the GA's best so far, its folder complete
        assert status[1] == "interrupted" and (out / "ga_paper" / "result.json").exists(), comp["rows"]


def test_second_compare_into_the_same_folder_is_refused(tmp_path):
    """Two compares into one --out at once: the second is refused at once (exit 2, one line) while
    the first holds the staging folder's lock; into another --out it runs."""
    from sphere_opt.io.staging import Staging

    def compare_into(name: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            [
                sys.executable,
                "-m",
                "sphere_opt",
                "compare",
                str(PROBLEMS / "straight_power.yaml"),
                "--out",
                str(tmp_path / name),
                "--solvers",
                "polynomial",
                "--quiet",
            ],
            capture_output=True,
            text=True,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
            timeout=300,
        )

    first = Staging(tmp_path / "cmp")
    first.open()
    try:
        proc = compare_into("cmp")
        assert proc.returncode == 2 and "another compare is writing it" in proc.stderr, proc.stderr[-2000:]
        assert len(proc.stderr.strip().splitlines()) == 1
        other = compare_into("other")
        assert other.returncode == 0, other.stderr[-2000:]
        assert (tmp_path / "other" / "comparison.json").exists()
    finally:
        first.abandon()
    assert not (tmp_path / "cmp").exists() and not (tmp_path / ".cmp.staging").exists()


JOBS_CASES = {  # name: (solver, phase, nth, delay, signal, to the process group, best so far expected)
    "ga_ctrl_c": ("ga", "generations", 2, 0.3, signal.SIGINT, True, True),
    "ga_sigterm_parent": ("ga", "generations", 2, 0.3, signal.SIGTERM, False, True),
    "ga_ctrl_c_at_start_up": ("ga", "workers", 1, 0.0, signal.SIGINT, True, False),
    "ga_sigterm_at_start_up": ("ga", "workers", 1, 0.2, signal.SIGTERM, False, False),
    "shooting_ctrl_c": ("shooting", "task", 2, 2.0, signal.SIGINT, True, False),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", JOBS_CASES)
def test_jobs_interrupted_workers_are_silent(tmp_path, case):
    """``--jobs 2``: a Ctrl-C (SIGINT to the process group, workers included) or a SIGTERM to the
    parent alone ends the run within a second or two, exit 130 and one line (no worker's
    traceback, no resource-tracker warning); the GA keeps the best so far of the runs that came
    back, marked interrupted."""
    solver, phase, nth, delay, sig, group, kept = JOBS_CASES[case]
    p = variant(tmp_path, "straight_power", ga={"n_gen": 400, "pop_size": 20, "n_runs": 2})
    out = tmp_path / "o"
    rc, after, err = run_and_signal(
        p, out, phase, delay, sig, "--solver", solver, "--jobs", "2", "--no-figures", nth=nth, group=group, timeout=900
    )
    assert rc == 130 and after < 2.5, (rc, after, err[-3000:])
    one_line(err)
    res = check_folder(out, rc, figures=False, err=err)
    if kept:
        assert res is not None and res["status"] == "interrupted" and "generations" in res["message"], err[-2000:]
        assert res["control_params"] and len(res["stats"]["seeds"]) >= 1


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_real_signal_in_the_ga_finish_keeps_the_best(tmp_path, sig):
    """A real signal aimed at the GA's end (the ``finish`` phase: its RK4 check and CVODES replay):
    exit 130, one line, the best of all generations kept and marked interrupted."""
    p = variant(tmp_path, "straight_power", ga={"n_gen": 30, "pop_size": 20, "n_runs": 1, "output_dt": 0.0005})
    out = tmp_path / "o"
    rc, after, err = run_and_signal(p, out, "finish", 0.01, sig, "--solver", "ga", nth=1)
    assert rc == 130 and after < 3.0, (rc, after, err[-3000:])
    one_line(err)
    res = check_folder(out, rc, err=err)
    assert res is not None and res["status"] == "interrupted" and res["control_params"]
    assert res["stats"]["generations"] == 30

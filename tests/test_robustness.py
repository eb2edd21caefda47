"""Bad input, sizes, output folders, strict JSON, seeds: the command line's promises.

``tests/bad_configs/`` holds malformed, hostile and impossible problem files; the first line of
each says the exit status and a fragment of the one-line error expected (``# expect 2: ...``).
They run through the command line's ``main`` in one subprocess (most fail while loading), and a
few through ``python -m sphere_opt`` itself.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sphere_opt.cli import main
from sphere_opt.cli.parser import build_parser
from sphere_opt.io.result import save_result

ROOT = Path(__file__).resolve().parents[1]
BAD = ROOT / "tests" / "bad_configs"
PROBLEMS = ROOT / "problems"

DRIVER = r"""
import contextlib, io, json, sys, time
from sphere_opt.cli import main
for path, out in zip(sys.argv[1::2], sys.argv[2::2]):
    err = io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(["solve", path, "--out", out, "--quiet", "--no-figures"])
    print(json.dumps({"path": path, "rc": rc, "err": err.getvalue(), "t": time.perf_counter() - t0}))
"""


def expectation(path: Path) -> tuple[int, str]:
    head = path.read_bytes().split(b"\n", 1)[0].decode()
    code, frag = head.removeprefix("# expect ").split(":", 1)
    return int(code), frag.strip()


def corpus() -> list[Path]:
    return sorted(BAD.glob("*.yaml"))


def _env():
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def test_corpus_is_large_and_documented():
    files = corpus()
    assert len(files) >= 60
    for f in files:
        code, frag = expectation(f)
        assert code in (1, 2) and frag, f


@pytest.fixture(scope="module")
def corpus_runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("corpus")
    args = []
    for f in corpus():
        args += [str(f), str(tmp / f.stem)]
    proc = subprocess.run(
        [sys.executable, "-c", DRIVER, *args], capture_output=True, text=True, cwd=tmp, env=_env(), timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    runs = {Path(r["path"]).name: r for r in map(json.loads, proc.stdout.splitlines())}
    return tmp, runs


@pytest.mark.parametrize("name", [f.name for f in corpus()])
def test_bad_config(corpus_runs, name):
    tmp, runs = corpus_runs
    code, frag = expectation(BAD / name)
    r = runs[name]
    err = r["err"]
    assert r["rc"] == code, err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert frag in err, err
    assert "Traceback" not in err
    if code == 2:
        assert not (tmp / Path(name).stem).exists()  # refused before anything was written
        if "_size_" in name:  # the memory guard: refused before any allocation
            assert r["t"] < 1.0, f"{name}: refused in {r['t']:.2f} s"
    else:  # a solver failure still writes its folder, complete
        assert json.loads((tmp / Path(name).stem / "result.json").read_text())["success"] is False
    assert not (tmp / "pwned_marker_dir").exists()  # an object tag is never executed


def test_real_entry_point_on_a_sample(tmp_path):
    for pattern in (
        "*_empty.yaml",
        "*_final_time_inf.yaml",
        "*_duplicate_top.yaml",
        "*_deep_flow_5000.yaml",
        "*_size_final_time_9e5.yaml",
        "*_binary_nul.yaml",
    ):
        path = next(BAD.glob(pattern))
        code, frag = expectation(path)
        proc = subprocess.run(
            [sys.executable, "-m", "sphere_opt", "solve", str(path), "--out", str(tmp_path / "o"), "--quiet"],
            capture_output=True,
            text=True,
            env=_env(),
            cwd=tmp_path,
        )
        assert proc.returncode == code and frag in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr


def test_yaml_errors_keep_line_and_column(tmp_path):
    p = tmp_path / "p.yaml"
    p.write_text("kind: optimize\nmodel: {name: planar_exact\nhorizon: {T: 1}\n")
    from sphere_opt.io.config import ConfigError, load_config

    with pytest.raises(ConfigError, match=r"line \d+, column \d+"):
        load_config(p)


def test_file_errors(tmp_path, capsys, monkeypatch):
    assert main(["solve", str(tmp_path), "--quiet"]) == 2
    assert "is a folder" in capsys.readouterr().err
    p = tmp_path / "p.yaml"
    p.write_text((PROBLEMS / "paper_fig4_forward.yaml").read_text())

    def denied(self, *a, **k):
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "open", denied)  # as an unreadable file does (root reads anything)
    assert main(["solve", str(p), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "cannot be read (permission denied)" in err and err.count("\n") == 1


@pytest.mark.parametrize("case", ["file", "under_file", "non_empty"])
def test_out_checked_before_solving(tmp_path, capsys, monkeypatch, case):
    import sphere_opt.solvers

    def must_not_run(*a, **k):
        pytest.fail("the solver ran before --out was checked")

    monkeypatch.setattr(sphere_opt.solvers, "solve", must_not_run)  # the CLI imports it at call time
    f = tmp_path / "a_file"
    f.write_text("x")
    out = {"file": f, "under_file": f / "sub" / "dir", "non_empty": tmp_path}[case]
    rc = main(["solve", str(PROBLEMS / "circle_3p5.yaml"), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: --out") and err.count("\n") == 1, err
    assert f.read_text() == "x"


def test_unwritable_out(tmp_path, capsys, monkeypatch):
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o500)
    if os.geteuid() == 0:  # root writes anywhere: make os.access answer as for a user
        real = os.access
        monkeypatch.setattr(os, "access", lambda path, mode: False if Path(path) == d else real(path, mode))
    try:
        assert main(["solve", str(PROBLEMS / "paper_fig4_forward.yaml"), "--out", str(d / "o"), "--quiet"]) == 2
        assert "not writable" in capsys.readouterr().err
    finally:
        d.chmod(0o700)


def test_force_replaces_the_folder_whole(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "history.json").write_text("{}")  # e.g. left by an earlier GA run
    (out / "convergence.png").write_text("old")
    prob = str(PROBLEMS / "paper_fig4_forward.yaml")
    assert main(["solve", prob, "--out", str(out), "--quiet", "--no-figures"]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["solve", prob, "--out", str(out), "--quiet", "--no-figures", "--force"]) == 2
    assert "not a result folder" in capsys.readouterr().err  # --force deletes only result folders
    (out / "result.json").write_text("{}")
    assert main(["solve", prob, "--out", str(out), "--quiet", "--no-figures", "--force"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["result.json", "trajectory.csv", "trajectory_dense.npz"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary folder left
    mode = (out / "result.json").stat().st_mode & 0o777
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask


def test_concurrent_saves_do_not_collide(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    from sphere_opt.io.config import load_problem
    from sphere_opt.solvers import solve

    problem, _ = load_problem(PROBLEMS / "paper_fig4_forward.yaml")
    res = solve(problem, "simulate", {"output_dt": 0.1})
    with ThreadPoolExecutor(4) as ex:
        outs = list(ex.map(lambda k: save_result(res, tmp_path / "o", figures=False, replace=False), range(4)))
    assert len(set(outs)) == 4
    for o in outs:
        assert json.loads((o / "result.json").read_text())["success"] is True


def test_result_json_is_strict(tmp_path):
    from sphere_opt.io.config import load_problem
    from sphere_opt.solvers import solve

    problem, _ = load_problem(PROBLEMS / "paper_fig4_forward.yaml")
    res = solve(problem, "simulate", {"output_dt": 0.1})
    res.stats["nan_value"] = float("nan")
    res.stats["inf_array"] = np.array([1.0, np.inf])
    out = save_result(res, tmp_path / "o", figures=False)
    text = (out / "result.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    d = json.loads(text, parse_constant=lambda c: pytest.fail(f"bare {c} in result.json"))
    assert d["stats"]["nan_value"] is None and d["stats"]["inf_array"] == [1.0, None]


def test_exit_codes_in_help():
    text = build_parser().format_help()
    for code in ("0 ", "1 ", "2 ", "130"):
        assert f"  {code}" in text
    args = build_parser().parse_args(["solve", "x", "--force", "--max-memory", "8", "--max-work", "1e12"])
    assert args.force and args.max_memory == 8.0 and args.max_work == 1e12


def test_size_limit_can_be_raised(tmp_path, capsys):
    from sphere_opt.io.config import load_problem, solver_options
    from sphere_opt.io.guard import Limits, check_size, estimate

    p = tmp_path / "p.yaml"
    p.write_text(
        (PROBLEMS / "paper_fig4_forward.yaml")
        .read_text()
        .replace("final_time: 20.0", "final_time: 2.0")
        .replace("output_dt: 0.02", "output_dt: 1.0e-5")
    )
    problem, cfg = load_problem(p)
    name, opts = solver_options(cfg)
    est = estimate(problem, name, opts)
    assert 2e5 < est.memory / 32 / 40 < 3e5  # ~2e5 samples of ~40 values
    with pytest.raises(ValueError, match="limit is 0.001 GB"):
        check_size(problem, name, opts, Limits(memory_gb=1e-3))
    assert check_size(problem, name, opts, Limits(memory_gb=1.0)) == est


def test_every_shipped_problem_is_within_the_default_limits():
    from sphere_opt.io.config import load_problem, solver_options
    from sphere_opt.io.guard import check_size
    from sphere_opt.solvers import available

    for f in sorted(PROBLEMS.glob("*.yaml")):
        problem, cfg = load_problem(f)
        for s in {solver_options(cfg)[0], *(["ga"] if cfg.kind == "optimize" and "ga" in available() else [])}:
            check_size(problem, s, solver_options(cfg, s)[1])


def test_run_seeds_are_disjoint_and_reproducible():
    from sphere_opt.core.seeds import run_seeds

    assert run_seeds(1, 3) == run_seeds(1, 3)
    assert not set(run_seeds(1, 2)) & set(run_seeds(2, 2))
    assert run_seeds(1, 2)[:1] == run_seeds(1, 1)  # more runs extend, never reshuffle


def test_same_seed_same_ga_result():
    from sphere_opt.io.config import load_problem
    from sphere_opt.solvers import solve

    problem, _ = load_problem(PROBLEMS / "straight_power.yaml")
    opts = {"pop_size": 8, "n_gen": 3, "n_runs": 2, "seed": 5, "compiled": False}
    a, b = solve(problem, "ga", opts), solve(problem, "ga", opts)
    assert a.stats["seeds"] == b.stats["seeds"] and np.array_equal(a.control_params, b.control_params)
    c = solve(problem, "ga", {**opts, "seed": 6})
    assert not set(a.stats["seeds"]) & set(c.stats["seeds"])


def test_spline_rule_in_torques():
    from sphere_opt.core.torques import ThreePieceSpline

    ThreePieceSpline.check_knots(1, 2, 3)
    for t1, t2, T in ((2, 1, 3), (1, 3, 3), (0, 1, 3), (1, 4, 3)):
        with pytest.raises(ValueError, match="0 < t1 < t2 < T"):
            ThreePieceSpline.check_knots(t1, t2, T)


@pytest.mark.parametrize("path", sorted(BAD.glob("*_size_*.yaml")), ids=lambda p: p.stem)
def test_memory_guard_refuses_before_allocating(path, tmp_path, capsys):
    """Each huge problem of the issue is refused in under a second, having allocated next to
    nothing (numpy's arrays are traced by tracemalloc)."""
    import tracemalloc

    from sphere_opt.io.config import load_problem

    load_problem(path)  # imports and the model build, outside the measurement
    tracemalloc.start()
    t0 = time.perf_counter()
    rc = main(["solve", str(path), "--out", str(tmp_path / "o"), "--quiet"])
    elapsed = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    err = capsys.readouterr().err
    assert rc == 2 and "the limit is" in err, err
    assert elapsed < 1.0 and peak < 20e6, (elapsed, peak)


REFUSALS = r"""
import contextlib, io, json, sys
from sphere_opt.cli import main
bad, damaged, problem, out = sys.argv[1:]
codes = []
for argv in (
    ["solve", bad, "--out", out, "--quiet"],
    ["validate", bad],
    ["solve", problem, "--seed", "-1", "--out", out],
    ["solve", problem, "--guess", damaged, "--out", out],
    ["plot", damaged],
    ["animate", damaged],
    ["compare", problem, "--solvers", "nope", "--out", out],
):
    with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
        try:
            codes.append(main(argv))
        except SystemExit as exc:  # argparse's refusals
            codes.append(exc.code)
heavy = sorted({m.split(".")[0] for m in sys.modules} & {"pymoo", "scipy", "matplotlib", "mujoco", "cma", "tqdm"})
print(json.dumps({"codes": codes, "heavy": heavy}))
"""


def test_refusals_import_no_heavy_module(tmp_path):
    """A refusal (a bad file, a bad command line, a damaged folder) is decided before pymoo, SciPy,
    matplotlib or MuJoCo is imported: those imports were most of a refusal's second."""
    damaged = tmp_path / "damaged"
    damaged.mkdir()
    (damaged / "result.json").write_text("42")
    args = [str(BAD / "011_param_inf.yaml"), str(damaged), str(PROBLEMS / "straight_power.yaml"), str(tmp_path / "o")]
    proc = subprocess.run(
        [sys.executable, "-c", REFUSALS, *args], capture_output=True, text=True, cwd=tmp_path, env=_env(), timeout=120
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    got = json.loads(proc.stdout.splitlines()[-1])
    assert got["codes"] == [2] * 7, got
    assert got["heavy"] == [], got
    assert not (tmp_path / "o").exists()

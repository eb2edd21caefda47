"""Issue 29: the readers of a result folder (``load_result``, ``plot``, ``animate``, ``crosscheck``,
``--guess``) check what they read: a damaged folder is one line naming the file and exit status 2,
the same from every command, never a traceback; and bounded reading of the files a problem names."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from sphere_opt.cli import main
from sphere_opt.core.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"


@pytest.fixture(scope="module")
def good(tmp_path_factory) -> Path:
    from sphere_opt.io.config import load_problem
    from sphere_opt.io.result import save_result
    from sphere_opt.solvers import solve

    problem, _ = load_problem(PROBLEMS / "paper_fig4_forward.yaml")
    return save_result(
        solve(problem, "simulate", {"output_dt": 0.1}), tmp_path_factory.mktemp("r") / "good", figures=False
    )


def _json(f: Path, value) -> None:
    (f / "result.json").write_text(json.dumps(value))


def _meta(f: Path) -> dict:
    return json.loads((f / "result.json").read_text())


def _csv_lines(f: Path) -> list[str]:
    return (f / "trajectory.csv").read_text().splitlines()


DAMAGE = {
    "json_42": (lambda f: _json(f, 42), "result.json: not a result"),
    "json_list": (lambda f: _json(f, []), "result.json: not a result"),
    "json_invalid": (lambda f: (f / "result.json").write_text("{"), "result.json: invalid JSON"),
    "no_solver": (lambda f: _json(f, {k: v for k, v in _meta(f).items() if k != "solver"}), "no 'solver' key"),
    "string_source": (lambda f: _json(f, {**_meta(f), "problem_source": "x"}), "problem_source must be a dict"),
    "string_metrics": (lambda f: _json(f, {**_meta(f), "metrics": "x"}), "metrics must be a dict"),
    "no_json": (lambda f: (f / "result.json").unlink(), "no result.json"),
    "empty_csv": (lambda f: (f / "trajectory.csv").write_text(""), "trajectory.csv: empty"),
    "header_only": (lambda f: (f / "trajectory.csv").write_text(_csv_lines(f)[0] + "\n"), "0 data rows"),
    "nan_row": (
        lambda f: (f / "trajectory.csv").write_text(
            "\n".join([*_csv_lines(f)[:3], ",".join(["nan"] * len(_csv_lines(f)[0].split(","))), *_csv_lines(f)[4:]])
            + "\n"
        ),
        "non-finite value",
    ),
    "text_cell": (
        lambda f: (f / "trajectory.csv").write_text(
            "\n".join([*_csv_lines(f)[:2], _csv_lines(f)[2].replace(",", ",x", 1), *_csv_lines(f)[3:]]) + "\n"
        ),
        "not a number",
    ),
    "ragged": (
        lambda f: (f / "trajectory.csv").write_text("\n".join([*_csv_lines(f)[:2], "1,2"]) + "\n"),
        "columns of the header",
    ),
    "csv_folder": (lambda f: ((f / "trajectory.csv").unlink(), (f / "trajectory.csv").mkdir()), "is a folder"),
    "csv_fifo": (lambda f: ((f / "trajectory.csv").unlink(), os.mkfifo(f / "trajectory.csv")), "not a regular file"),
}


@pytest.fixture(params=sorted(DAMAGE))
def damaged(request, good, tmp_path) -> tuple[Path, str]:
    f = tmp_path / request.param
    shutil.copytree(good, f)
    damage, fragment = DAMAGE[request.param]
    damage(f)
    return f, fragment


def test_load_result_refuses_damage(damaged):
    from sphere_opt.io.result import load_result

    folder, fragment = damaged
    with pytest.raises(ConfigError, match=fragment) as exc:
        load_result(folder)
    assert str(folder) in str(exc.value) and "\n" not in str(exc.value)


@pytest.mark.parametrize("command", ["plot", "animate", "crosscheck", "guess"])
def test_every_reader_refuses_damage_alike(damaged, command, capsys, tmp_path):
    folder, fragment = damaged
    argv = {
        "plot": ["plot", str(folder), "--quiet"],
        "animate": ["animate", str(folder), "--out", str(tmp_path / "a.gif")],
        "crosscheck": ["crosscheck", str(folder), "--no-figures"],
        "guess": [
            "solve",
            str(PROBLEMS / "circle_3p5.yaml"),
            "--guess",
            str(folder),
            "--out",
            str(tmp_path / "o"),
            "--quiet",
        ],
    }[command]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and fragment in err and str(folder) in err, err


def test_the_good_folder_still_loads(good):
    from sphere_opt.io.result import load_result

    assert load_result(good).solver == "simulate"


def test_two_plots_of_one_folder_at_once(good, tmp_path):
    folder = tmp_path / "f"
    shutil.copytree(good, folder)
    cmd = [sys.executable, "-m", "sphere_opt", "plot", str(folder), "--quiet"]
    procs = [subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    errs = [p.communicate(timeout=120)[1] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], errs
    assert not [p.name for p in folder.iterdir() if ".tmp." in p.name]  # no temporary file left


def test_figure_temporary_names_are_unique(tmp_path, monkeypatch):
    from sphere_opt.io.plots import style

    seen = []

    class Fig:
        def tight_layout(self):
            pass

        def savefig(self, name, **kw):
            seen.append(name)
            Path(name).write_text("x")

    monkeypatch.setattr(style, "plt", lambda: type("P", (), {"close": staticmethod(lambda f: None)}))
    style.save(Fig(), tmp_path, "a")
    style.save(Fig(), tmp_path, "a")
    assert len(set(seen)) == 2 and (tmp_path / "a.png").read_text() == "x"


CSV_PATH = "kind: optimize\nmodel: {{name: full_3d}}\nhorizon: {{T: 2}}\npath: {{type: csv, csv: {csv}}}\n"
SAMPLES = (
    "kind: simulate\nmodel: {{name: full_3d}}\nfinal_time: 1\ntorques:\n  tau1: {{type: samples, csv: {csv}}}\n"
    "  tau2: {{type: constant, value: 0}}\n"
)


def _special(tmp_path: Path, kind: str) -> Path:
    if kind == "fifo":
        os.mkfifo(tmp_path / "fifo")
        return tmp_path / "fifo"
    if kind == "folder":
        (tmp_path / "folder").mkdir()
        return tmp_path / "folder"
    return Path("/dev/zero")


@pytest.mark.parametrize("kind", ["fifo", "folder", "dev_zero"])
@pytest.mark.parametrize("where", ["problem", "extends", "csv_path", "samples_csv"])
def test_only_regular_files_are_read(tmp_path, capsys, kind, where):
    target = _special(tmp_path, kind)
    problem = tmp_path / "p.yaml"
    text = {
        "problem": None,
        "extends": f"extends: {target}\n",
        "csv_path": CSV_PATH.format(csv=target),
        "samples_csv": SAMPLES.format(csv=target),
    }[where]
    if text is None:
        problem = target
    else:
        problem.write_text(text)
    assert main(["validate", str(problem)]) == 2  # would block on a FIFO, or read /dev/zero until memory ran out
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(target) in err and ("not a regular file" in err or "is a folder" in err), err


def test_csv_size_and_row_limits(tmp_path, capsys):
    from sphere_opt.io.files import CSV_MAX_BYTES, CSV_MAX_ROWS

    big = tmp_path / "big.csv"
    with open(big, "w") as fh:  # as large as 3 million rows, without writing them (a sparse file)
        fh.write("x,y\n")
        fh.truncate(CSV_MAX_BYTES + 1)
    rows = tmp_path / "rows.csv"
    rows.write_text("x,y\n" + "".join(f"{k * 1e-3:.3f},0\n" for k in range(CSV_MAX_ROWS + 1)))
    for f, fragment in ((big, "larger than"), (rows, f"more than the {CSV_MAX_ROWS}")):
        (tmp_path / "p.yaml").write_text(CSV_PATH.format(csv=f.name))
        assert main(["validate", str(tmp_path / "p.yaml")]) == 2
        err = capsys.readouterr().err
        assert fragment in err and f.name in err and err.count("\n") == 1, err

"""The documentation is tested: every Python block of docs/ runs, every problem file it names
exists, the generated reference covers every model quantity and metric, the generated pages are
up to date with benchmarks/results/ and problems/, and the site builds with --strict.

The README's Python block runs in tests/test_api.py (against the CLI's numbers)."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(p for p in DOCS.rglob("*.md"))
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)
# blocks that take longer than a few seconds (none at present): page name -> reason
SLOW_PAGES: dict[str, str] = {}


def _hooks(name: str):
    spec = importlib.util.spec_from_file_location(name, DOCS / "hooks" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def python_pages() -> list:
    out = []
    for p in PAGES:
        if BLOCK.search(p.read_text()):
            rel = str(p.relative_to(DOCS))
            marks = [pytest.mark.slow] if rel in SLOW_PAGES else []
            out.append(pytest.param(p, id=rel, marks=marks))
    return out


def test_docs_have_python_blocks():
    assert len(python_pages()) >= 5, "the tutorials and how-to guides show the library in Python"


@pytest.mark.parametrize("page", python_pages())
def test_python_blocks_of_a_page_run(page, tmp_path, monkeypatch):
    """A page's blocks run in order in one namespace, from a folder where problems/ is the repo's."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "problems").symlink_to(ROOT / "problems")
    ns: dict = {"__name__": "__docs__"}
    for k, block in enumerate(BLOCK.findall(page.read_text()), 1):
        exec(compile(block, f"{page.relative_to(ROOT)} block {k}", "exec"), ns)


def test_problem_files_named_in_the_docs_exist():
    named = set()
    for p in [*PAGES, ROOT / "README.md"]:
        named |= set(re.findall(r"problems/[A-Za-z0-9_]+\.(?:yaml|csv)", p.read_text()))
    assert named, "the docs name problem files"
    missing = sorted(n for n in named if not (ROOT / n).exists())
    assert not missing, f"named in the docs but not in problems/: {missing}"


def test_every_report_quantity_and_metric_has_a_unit():
    from sphere_opt import load_problem, solve
    from sphere_opt.models import MODELS, build_model

    q = _hooks("quantities")
    for name in MODELS:
        missing = [r for r in build_model(name).report_names if r not in q.REPORT]
        assert not missing, f"docs/hooks/quantities.py: no unit for {name}'s {missing}"
    assert "t" in q.REPORT  # trajectory.csv's first column; the others are the models' report quantities
    for f, sets in (("straight_power", ["collocation.intervals=20"]), ("circle_3p5", [])):
        problem, _ = load_problem(ROOT / "problems" / f"{f}.yaml", sets)
        if f == "circle_3p5":  # a path problem's metrics without solving: the robot standing still
            import numpy as np

            from sphere_opt.core.metrics import compute_metrics

            m = problem.model
            rep = m.evaluate_report(np.tile(problem.x0[:, None], (1, 3)), np.zeros((m.nu, 3)))
            keys = compute_metrics(problem, rep, np.array([0.0, 1.0, 2.0]))
        else:
            keys = solve(problem).metrics
        missing = sorted(k for k in keys if k not in q.METRICS)
        assert not missing, f"docs/hooks/quantities.py: no unit for the metrics {missing}"


def test_every_problem_file_key_is_described():
    from sphere_opt.io.config import json_schema

    schema = json_schema()
    missing = [
        f"{where}.{k}"
        for where, node in [("top", schema), *schema["$defs"].items()]
        for k, v in node.get("properties", {}).items()
        if not v.get("description")
    ]
    assert not missing, f"keys without a Field description: {missing}"


def test_generated_parts_render():
    gen = _hooks("generate")
    pages = {p: p.read_text() for p in PAGES}
    asked = {m for text in pages.values() for m in gen.MARK.findall(text)}
    assert asked == set(gen.PARTS), "every generated part is used, and only those"
    cli = gen.render("<!-- generated: cli -->")
    for command in ("solve", "validate", "schema", "plot", "compare", "crosscheck", "animate"):
        assert f"## sphere-opt {command}" in cli
    schema = gen.render("<!-- generated: problem-file -->")
    assert "| `collocation.intervals` | int >= 2 <= 5000 or null | `null` | - |" in schema
    assert "| `bounds.tau_rate` |" in schema and "| N m/s |" in schema


def test_generated_pages_are_up_to_date(tmp_path):
    """benchmarks/paper_tables.py --no-solve, run into a copy, changes nothing: the README's results
    table and the catalogue, results and benchmarks pages match benchmarks/results/ and problems/."""
    import shutil

    docs = tmp_path / "docs"
    shutil.copytree(DOCS, docs, ignore=shutil.ignore_patterns("figures", "hooks"))
    readme = tmp_path / "README.md"
    shutil.copy(ROOT / "README.md", readme)
    env = {**__import__("os").environ, "PYTHONPATH": str(ROOT)}
    subprocess.run(
        [
            sys.executable,
            str(ROOT / "benchmarks" / "paper_tables.py"),
            "--no-solve",
            "--readme",
            str(readme),
            "--docs",
            str(docs),
        ],
        check=True,
        capture_output=True,
        env=env,
    )
    assert readme.read_text() == (ROOT / "README.md").read_text(), "run python benchmarks/paper_tables.py --no-solve"
    for page in ("results.md", "benchmarks.md", "reference/catalogue.md"):
        assert (docs / page).read_text() == (DOCS / page).read_text(), (
            f"docs/{page} is stale: run python benchmarks/paper_tables.py --no-solve"
        )


def test_site_builds_strict(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    pytest.importorskip("material")
    env = {**__import__("os").environ, "PYTHONPATH": str(ROOT), "NO_MKDOCS_2_WARNING": "1"}
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "mkdocs",
            "build",
            "--strict",
            "-f",
            str(ROOT / "mkdocs.yml"),
            "-d",
            str(tmp_path / "site"),
        ],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    assert (tmp_path / "site" / "reference" / "problem-file" / "index.html").exists()

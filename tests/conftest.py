"""Test tiers: fast unit and physics tests by default; ``--slow`` adds the regression and
end-to-end runs of every problems/*.yaml (marked ``@pytest.mark.slow``), as CI does."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"


def pytest_configure(config):
    """Hypothesis keeps its caches in ``.hypothesis/`` of the folder pytest starts in, the checkout
    as a rule: in a temporary folder instead, removed at the end (unless one is set already)."""
    import os
    import shutil
    import tempfile

    if os.environ.get("HYPOTHESIS_STORAGE_DIRECTORY"):
        return
    folder = tempfile.mkdtemp(prefix="sphere_opt_hypothesis_")
    os.environ["HYPOTHESIS_STORAGE_DIRECTORY"] = folder

    def cleanup():
        os.environ.pop("HYPOTHESIS_STORAGE_DIRECTORY", None)
        shutil.rmtree(folder, ignore_errors=True)

    config.add_cleanup(cleanup)


def pytest_addoption(parser):
    parser.addoption("--slow", action="store_true", default=False, help="also run tests marked slow")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--slow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session", autouse=True)
def _private_cache(tmp_path_factory):
    """Compiled rollouts go to a cache private to the test session, and no solve starts a
    background compile (``dynamics.background``; its own tests turn it on), so that no test's
    timing or cache depends on another's leftover gcc."""
    import os

    names = ("SPHERE_OPT_CACHE", "SPHERE_OPT_BACKGROUND_COMPILE")
    old = {k: os.environ.get(k) for k in names}
    os.environ["SPHERE_OPT_CACHE"] = str(tmp_path_factory.mktemp("so_cache"))
    os.environ["SPHERE_OPT_BACKGROUND_COMPILE"] = "0"
    yield
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


@pytest.fixture(scope="session", autouse=True)
def _children_import_this_checkout():
    """``python -m sphere_opt`` started by a test imports this checkout's package, not whichever
    one is installed: the tests run in temporary folders (below), where the current folder no
    longer puts the checkout on the child's path."""
    import os

    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join([str(ROOT), *([old] if old else [])])
    yield
    if old is None:
        os.environ.pop("PYTHONPATH", None)
    else:
        os.environ["PYTHONPATH"] = old


@pytest.fixture(autouse=True)
def _cwd_in_a_temporary_folder(tmp_path_factory, monkeypatch):
    """Each test runs in an empty folder of its own (not its ``tmp_path``): a relative path that
    is written (the CLI's default ``out/``) lands there, never in the checkout or the folder
    pytest was started from, and a test that reads a relative path fails wherever it runs."""
    monkeypatch.chdir(tmp_path_factory.mktemp("cwd"))

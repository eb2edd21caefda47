"""Test tiers: fast unit and physics tests by default; ``--slow`` adds the regression and
end-to-end runs of every problems/*.yaml (marked ``@pytest.mark.slow``), as CI does."""
from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"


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
    """Compiled rollouts go to a cache private to the test session."""
    import os

    old = os.environ.get("SPHERE_OPT_CACHE")
    os.environ["SPHERE_OPT_CACHE"] = str(tmp_path_factory.mktemp("so_cache"))
    yield
    if old is None:
        os.environ.pop("SPHERE_OPT_CACHE", None)
    else:
        os.environ["SPHERE_OPT_CACHE"] = old

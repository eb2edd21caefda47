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

"""What a results file records about how it was made: the git commit and the versions."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def git_commit(where: str | Path | None = None, exclude: tuple[str, ...] = ()) -> str | None:
    """The git commit of the source tree (``+dirty`` when it has uncommitted changes outside the
    ``exclude`` paths, relative to the top of the checkout), or None outside a git checkout."""
    import subprocess

    cwd = Path(where or Path(__file__).resolve().parent)
    spec = ["--", ":(top)", *(f":(top,exclude){p}" for p in exclude)] if exclude else []
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=cwd, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", *spec],
            cwd=cwd,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return head + ("+dirty" if dirty else "")


def provenance() -> dict[str, Any]:
    """What a results file records about how it was made: ``commit`` and ``versions``."""
    return {"commit": git_commit(), "versions": versions()}


def versions() -> dict[str, str]:
    """Versions of the package and its numerical dependencies."""
    import platform

    import casadi

    from .. import __version__

    out = {
        "sphere_opt": __version__,
        "casadi": casadi.__version__,  # type: ignore[attr-defined]  # not in its stubs
        "numpy": np.__version__,
        "python": platform.python_version(),
    }
    try:
        import pymoo

        out["pymoo"] = pymoo.__version__
    except ImportError:  # pragma: no cover - pymoo is a core dependency
        pass
    return out

"""The errors a user sees, each one line: what the command line turns into an exit status.

* :class:`ConfigError` (exit 2): bad input, a problem file, a ``--set`` or a command-line value.
* :class:`RunRefused` (exit 2): a run refused before it starts (too large, an unusable folder).
* :class:`RunFailed` (exit 1): a run that ended without the result it was asked for.
"""

from __future__ import annotations

import os


class ConfigError(ValueError):
    """A problem file or a command-line value is invalid; the message is one line."""


class RunRefused(ValueError):
    """A run refused before it starts (too large, or an unusable output folder); one line."""


class RunFailed(Exception):
    """A run that did not give the result asked for (a solver failed, a check disagreed); one line."""


def os_error_message(path: str | os.PathLike[str], exc: OSError) -> str:
    """One line saying why the file ``path`` could not be read."""
    if isinstance(exc, FileNotFoundError):
        return f"{path}: no such file"
    if isinstance(exc, IsADirectoryError):
        return f"{path}: is a folder, not a file"
    if isinstance(exc, PermissionError):
        return f"{path}: cannot be read (permission denied)"
    return f"{path}: cannot be read ({exc.strerror or type(exc).__name__})"

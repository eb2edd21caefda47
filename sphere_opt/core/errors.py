"""The errors a user sees, each one line: what the command line turns into an exit status.

* :class:`ConfigError` (exit 2): bad input, a problem file, a ``--set`` or a command-line value.
* :class:`RunRefused` (exit 2): a run refused before it starts (too large, an unusable folder).
* :class:`RunFailed` (exit 1): a run that ended without the result it was asked for.
"""

from __future__ import annotations

import os
import re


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


# CasADi's wrapping lines: "Error in Function::call for 'f' [Ipopt...] at .../function.cpp:1655:" and the
# source location that prefixes its assertion ("…/nlpsol.cpp:731: Assertion "lb <= ub" failed:")
_CASADI_CALL = re.compile(r"^Error in Function::call for '([^']*)' \[\w+\] at \S+:\d+:$")
_CASADI_WHERE = re.compile(r"^\S+\.(?:cpp|hpp|c|h):\d+: ")


def one_line(exc: BaseException | str) -> str:
    """The line of an error message that says what went wrong: the first line, except for CasADi's
    errors, whose first lines only say where (``Error in Function::call for 'collocation' ...``):
    then their last line, the cause ("LBX[0] <= UBX[0] was violated"), named by the function."""
    text = str(exc).strip()
    if not text:
        return type(exc).__name__ if isinstance(exc, BaseException) else ""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    call = _CASADI_CALL.match(lines[0])
    if call is None:
        return lines[0]
    causes = [ln for ln in lines if not _CASADI_CALL.match(ln)]
    if not causes:
        return lines[0]
    cause = _CASADI_WHERE.sub("", causes[-1])
    if cause.startswith("Assertion ") and cause.endswith("failed:") and len(causes) == 1:
        cause = cause.removesuffix(":")
    return f"{call.group(1)}: {cause}"

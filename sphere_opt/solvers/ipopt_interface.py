"""What the IPOPT solvers pass to IPOPT and read back: raw options, checked when a solver section
is read (:data:`IpoptOptions`), and the iteration count (:func:`iterations`).

Raw options (a solver section's ``ipopt:``): IPOPT itself only objects once a solver is made
or, for a linear solver it cannot load, once it starts solving: a CasADi error naming no option,
or a failed run "after" an uninitialised iteration count. :data:`IpoptOptions` is the field type
of those sections: it tries the options on a one-variable NLP (a few milliseconds, once per set
of options and process) and rejects, with their names, those IPOPT will not take: an unknown
option, a value of the wrong type or out of its range, or a linear solver this IPOPT cannot load
(HSL's and Pardiso need libraries that are not installed with CasADi). IPOPT's own text about
them is dropped.
"""

from __future__ import annotations

import ctypes
import functools
import io
import math
import os
from contextlib import contextmanager, redirect_stdout
from typing import Annotated, Any

import casadi as ca
from pydantic import AfterValidator, BeforeValidator

# options the check leaves out: it must not create or read files
UNCHECKED = frozenset({"output_file", "option_file_name"})


@contextmanager
def c_stdout(path: str):
    """Send the process' C-level standard output (IPOPT's) to ``path`` for the block."""
    libc = ctypes.CDLL(None)
    libc.fflush(None)
    saved = os.dup(1)
    with open(path, "w") as f:
        os.dup2(f.fileno(), 1)
    try:
        yield
    finally:
        libc.fflush(None)
        os.dup2(saved, 1)
        os.close(saved)


@functools.lru_cache(maxsize=256)
def _accepted(items: tuple) -> bool:
    """IPOPT makes a solver with these options and starts solving with them."""
    x = ca.SX.sym("x")
    opts: dict[str, Any] = {
        "ipopt": {"print_level": 0, "sb": "yes", **dict(items)},
        "print_time": False,
        "error_on_fail": False,
    }
    try:
        with c_stdout(os.devnull), redirect_stdout(io.StringIO()):  # CasADi writes IPOPT's text to Python's
            solver = ca.nlpsol("ipopt_check", "ipopt", {"x": x, "f": (x - 1) ** 2, "g": x}, opts)
            solver(x0=0.0, lbg=-2.0, ubg=2.0)
    except RuntimeError:
        return False
    return solver.stats().get("return_status") != "Invalid_Option"


def check(options: dict) -> dict:
    """``options`` when IPOPT takes them all; else ValueError naming those it rejects."""
    items = tuple(sorted((k, v) for k, v in options.items() if k not in UNCHECKED))
    if not items or _accepted(items):
        return options
    bad = [(k, v) for k, v in items if not _accepted(((k, v),))] or list(items)
    raise ValueError(
        "IPOPT does not take "
        + ", ".join(f"{k} = {v!r}" for k, v in bad)
        + ": an unknown option, a value of the wrong type or out of its range, or a linear "
        "solver this IPOPT cannot load (HSL's and Pardiso need libraries not installed here)"
    )


def numbers(options):
    """Values as IPOPT reads them: one written as a number but read as a string (YAML reads
    ``1e-4`` so, without a dot) is the number, IPOPT's string options being words; a YAML
    boolean (``yes``, ``no``, ``true``) is IPOPT's ``yes`` or ``no``."""
    if not isinstance(options, dict):
        return options
    out = {}
    for k, v in options.items():
        if isinstance(v, bool):
            v = "yes" if v else "no"
        elif isinstance(v, str):
            for kind in (int, float):
                try:
                    v = kind(v)
                    break
                except ValueError:
                    pass
        if isinstance(v, float) and not math.isfinite(v):  # IPOPT takes tol = nan and never converges
            raise ValueError(f"{k}: must be a finite number, got {v}")
        out[k] = v
    return out


IpoptOptions = Annotated[dict[str, float | int | str], BeforeValidator(numbers), AfterValidator(check)]


# IPOPT's return statuses for a problem it refused before iterating
REFUSED = frozenset({"Invalid_Option", "Invalid_Problem_Definition", "Not_Enough_Degrees_Of_Freedom"})


def iterations(stats: dict) -> int:
    """IPOPT's iteration count from a CasADi nlpsol's ``stats()``; 0 when IPOPT stopped before its
    first iteration (a problem it refused, e.g. ``Not_Enough_Degrees_Of_Freedom``), where the
    count it leaves is uninitialised memory (seen: -310100352 and 1461876352)."""
    n = int(stats.get("iter_count", 0))
    return n if 0 <= n < 2**30 and stats.get("return_status") not in REFUSED else 0

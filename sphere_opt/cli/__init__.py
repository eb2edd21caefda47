"""Command line: ``sphere-opt {solve,validate,schema,plot,compare,crosscheck,animate,track} ...``
(or ``python -m sphere_opt``). Every argparse parser of the package is in :mod:`.parser`; the
commands are in :mod:`.solve` (solve, validate, schema, plot), :mod:`.studies` (compare,
crosscheck, animate) and :mod:`.track` (track).

Bad input and solver failures end with one line on stderr and a non-zero exit status
(:data:`sphere_opt.cli.parser.EXIT_CODES`). SIGINT (Ctrl-C) and SIGTERM are handled alike
(:mod:`sphere_opt.core.interrupts`).
"""

from __future__ import annotations

import sys

from ..core.errors import ConfigError, RunFailed, RunRefused, one_line


def main(argv: list[str] | None = None) -> int:
    from ..core import interrupts

    interrupts.reset()  # a signal of an earlier call in this process is not this run's
    handlers = interrupts.install()
    try:
        return _run(argv)
    except KeyboardInterrupt as exc:  # from the first import on: a Ctrl-C is never a traceback
        why = interrupts.signal_name() or "SIGINT"
        return _fail(f"interrupted ({why}){f' {exc}' if str(exc) and str(exc) != why else ''}", 130)
    except BaseException:  # a KeyboardInterrupt an extension turned into its own error (pyo3's PanicException)
        if not interrupts.requested() or sys.exc_info()[0] is SystemExit:
            raise
        return _fail(f"interrupted ({interrupts.signal_name()})", 130)
    finally:
        interrupts.uninstall(handlers)


def _run(argv: list[str] | None) -> int:
    """Parse the command line and run its command; an error is one line and an exit status."""
    from ..core import interrupts

    with interrupts.phase("imports"):  # flag only, then acted on: a KeyboardInterrupt inside an extension's
        from .parser import build_parser  # import (pydantic_core's) became a Rust panic and a traceback

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, RunRefused) as exc:
        return _fail(exc, 2)
    except RunFailed as exc:
        return _fail(exc, 1)
    except MemoryError:
        return _fail("out of memory (raise --max-memory only if the machine has the memory)", 1)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return _fail(f"{where}{exc.strerror or exc}", 1)
    except (ValueError, RuntimeError) as exc:
        if interrupts.requested():  # raised where a signal landed inside CasADi or CVODES
            return _fail(f"interrupted ({interrupts.signal_name()}): {one_line(exc)}", 130)
        return _fail(exc, 1)


def _fail(exc, code: int) -> int:
    print(f"error: {one_line(exc)}", file=sys.stderr)
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

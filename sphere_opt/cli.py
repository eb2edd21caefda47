"""Command line: ``sphere-opt {solve,validate,schema,plot,compare} ...`` (or ``python -m sphere_opt``).

Bad input and solver failures end with one line on stderr and a non-zero exit status
(:data:`EXIT_CODES`). SIGINT (Ctrl-C) and SIGTERM are handled alike (:mod:`.interrupts`).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


EXIT_CODES = """exit status:
  0    success
  1    the solver failed, the problem is infeasible, or the result did not replay
  2    bad input: an invalid problem file or command line, a run refused as too large,
       an output folder that cannot be used
  130  interrupted (SIGINT or SIGTERM); the result folder is then complete or absent

result folders: an existing non-empty folder is refused unless --force, which replaces it
whole. An interrupted run writes result.json (status "interrupted": the GA's best so far,
replayed, or IPOPT's last iterate, not replayed) and trajectory.csv, without figures."""


class CLIError(Exception):
    """A one-line user-facing error."""


def _default_out(problem_path: str, solver: str) -> Path:
    return Path("out") / f"{Path(problem_path).stem}_{solver}"


def load_guess(folder: str | None):
    """The saved Result in ``folder`` (``--guess``), or None."""
    if folder is None:
        return None
    from .io.config import ConfigError
    from .io.result import Result

    try:
        return Result.load(folder)
    except (ValueError, OSError) as exc:
        raise ConfigError(f"--guess {folder}: {str(exc).splitlines()[0]}") from None


def seed_option(name: str, seed: int | None) -> dict | None:
    """The options change that ``--seed`` asks of solver ``name`` (None without --seed)."""
    if seed is None:
        return None
    from .io.config import ConfigError
    from .solvers import registry

    if "seed" not in registry.get(name).Options.model_fields:
        raise ConfigError(f"--seed: solver {name!r} has no seed (it is deterministic)")
    return {"seed": seed}


def checked_solver(problem, solver: str | None = None) -> str:
    """The solver to run (``--solver``, else the file's, else by kind); exit 2 when it does not
    apply to the problem."""
    from .io.config import ConfigError
    from .solvers import applicable_solver

    try:
        return applicable_solver(problem, solver)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def cmd_solve(args) -> int:
    from . import interrupts
    from .io.config import load_problem
    from .solvers import options_for
    from .solvers import solve

    problem, cfg = load_problem(args.problem, args.set)
    name = checked_solver(problem, args.solver)
    out = Path(args.out) if args.out else _default_out(args.problem, name)
    options = options_for(problem, name, seed_option(name, args.seed))
    out = _prepare_run(args, problem, name, options, out)
    from . import executors

    with interrupts.phase("solve"), executors.for_command(args):
        result = solve(problem, name, options, guess=load_guess(args.guess), progress=not args.quiet,
                       verbose=args.verbose)
    out = _save(args, result, out)
    if args.crosscheck and result.status != "interrupted":
        from .studies.crosscheck.command import crosscheck_folder, summary_lines

        lines = summary_lines(crosscheck_folder(out, figures=not args.no_figures))
        if not args.quiet:
            print("\n".join(lines))
    m = result.replay_metrics or result.metrics
    keys = [k for k in ("objective", "final_time", "final_position", "distance", "peak_power1", "peak_power2",
                        "peak_power_sum", "boundary_error", "max_path_error", "max_path_error_pct",
                        "energy_work_residual") if k in m]
    if not args.quiet:
        print(f"{problem.name} [{name}] {'ok' if result.success else 'FAILED'}: {result.message}")
        for k in keys:
            print(f"  {k:22s} {_fmt(m[k])}")
        from .studies.compare import paper_figures

        for metric, unit, value in paper_figures(cfg.paper):  # the paper's figure beside ours, same quantity
            print(f"  paper {metric} {value:g} {unit}; ours {_fmt(m.get(metric))} {unit}"
                  f"{'' if result.success else ' (flagged run: not a result)'}")
        print(f"  wall time {result.stats.wall_time_s:.3f} s; results in {out}/")
    if result.status == "interrupted":
        print(f"error: {problem.name}: interrupted; the best result so far is in {out}/", file=sys.stderr)
        return 130
    if not result.success:
        raise CLIError(f"{problem.name}: {name} failed: {result.message} (results written to {out}/)")
    return 0


def _prepare_run(args, problem, name, options, out: Path) -> Path:
    """Refuse, before solving, an unusable output folder or a run too large (exit status 2)."""
    from .io.guard import Limits, check_output, check_size

    check_output(out, args.force)
    check_size(problem, name, options, Limits(args.max_memory, args.max_work))
    return out


def _save(args, result, out: Path) -> Path:
    """Save the result folder whole (no figures after an interrupt); returns where it went."""
    from . import interrupts
    from .core.stats import Status

    if interrupts.requested() and result.status != "interrupted":  # came where the solver did not look
        result.status, result.success = Status.INTERRUPTED, False
        result.message = f"interrupted ({interrupts.signal_name()}) at the end of the run: {result.message}"
    interrupted = result.status == "interrupted"
    formats = tuple(dict.fromkeys(("png", *args.format)))  # the PNGs always, and what --format adds
    saved = result.save(out, figures=not (args.no_figures or interrupted), replace=args.force, formats=formats)
    if saved != out:
        print(f"warning: {out} appeared during the run (another run?); results written to {saved}/", file=sys.stderr)
    if interrupts.pending():  # a signal while the folder was renamed into place
        raise KeyboardInterrupt(f"after the run ended ({result.status}); its result is in {saved}/")
    return saved


def _fmt(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(z) for z in v) + "]"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def cmd_validate(args) -> int:
    from .io.config import load_problem
    from .io.guard import check_size
    from .solvers import options_for

    for p in args.problems:
        problem, cfg = load_problem(p, args.set)
        name = checked_solver(problem)
        check_size(problem, name, options_for(problem, name))
        print(f"{p}: ok ({cfg.kind}, model {problem.model.name}, solver {name})")
    return 0


def cmd_schema(args) -> int:
    from .io.config import json_schema

    print(json.dumps(json_schema(), indent=2))
    return 0


def cmd_plot(args) -> int:
    from .io.config import ConfigError
    from .io.plots import save_figures
    from .io.result import Result

    try:
        result = Result.load(args.folder)
    except ValueError as exc:
        raise ConfigError(str(exc).splitlines()[0]) from None
    out = Path(args.out) if args.out else Path(args.folder)
    out.mkdir(parents=True, exist_ok=True)
    files = save_figures(result, out)
    if not args.quiet:
        print(f"{len(files)} figures of {result.problem.name} [{result.solver}] written to {out}/")
    return 0


def _add_set(p) -> None:
    p.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE",
                   help="override a problem-file entry, validated like the file; VALUE is YAML "
                        "(e.g. --set collocation.intervals=50 --set bounds.tau=[-3,3]); repeatable")


def add_solve_command(sub) -> None:
    from .solvers import registry

    s = sub.add_parser("solve", help="solve (or simulate) a problem file and write a result folder")
    s.add_argument("problem", help="problems/<name>.yaml")
    s.add_argument("--out", help="result folder (default out/<problem>_<solver>)")
    s.add_argument("--solver", choices=registry.names(), help="override the file's solver")
    _add_set(s)
    s.add_argument("--seed", type=int, help="random seed of the solver (GA), instead of the file's")
    s.add_argument("--guess", metavar="FOLDER", help="warm-start from the result saved in FOLDER")
    talk = s.add_mutually_exclusive_group()
    talk.add_argument("--verbose", action="store_true",
                      help="IPOPT's own log (collocation); a table row per generation (GA)")
    talk.add_argument("--quiet", action="store_true", help="no progress or summary")
    s.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    s.add_argument("--format", type=_formats, default=("png",), metavar="FMT[,FMT]",
                   help="figure formats, from png,pdf,svg (default png; the PNGs are always written)")
    s.add_argument("--crosscheck", action="store_true", help="also replay the result in MuJoCo (sphere_opt[mujoco])")
    s.add_argument("--force", action="store_true", help="replace an existing result folder whole")
    s.add_argument("--max-memory", type=float, default=4.0, metavar="GB",
                   help="refuse a run estimated to hold more than this (default 4 GB)")
    s.add_argument("--max-work", type=float, default=2e10, metavar="STEPS",
                   help="refuse a run estimated to take more model steps than this (default 2e10)")
    from .executors import add_arguments

    add_arguments(s)
    s.set_defaults(func=cmd_solve)


def add_validate_command(sub) -> None:
    v = sub.add_parser("validate", help="check problem files without solving")
    v.add_argument("problems", nargs="+")
    _add_set(v)
    v.set_defaults(func=cmd_validate)


def add_schema_command(sub) -> None:
    sc = sub.add_parser("schema", help="print the JSON Schema of problem files (every solver option included)")
    sc.set_defaults(func=cmd_schema)


def add_plot_command(sub) -> None:
    p = sub.add_parser("plot", help="redraw the figures of a saved result folder")
    p.add_argument("folder", help="a result folder (written by solve)")
    p.add_argument("--out", help="where to write the figures (default: the folder itself)")
    p.add_argument("--quiet", action="store_true", help="no summary line")
    p.set_defaults(func=cmd_plot)


def _add_compare_command(sub) -> None:
    from .studies.compare import add_compare_command

    add_compare_command(sub)


def _add_crosscheck_command(sub) -> None:
    from .studies.crosscheck.command import add_crosscheck_command

    add_crosscheck_command(sub)


def _add_animate_command(sub) -> None:
    from .io.animate import add_animate_command

    add_animate_command(sub)


# The subcommands, in --help order: one function each, adding its parser to ``sub``.
COMMANDS = (add_solve_command, add_validate_command, add_schema_command, add_plot_command, _add_compare_command,
            _add_crosscheck_command, _add_animate_command)


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    ap = argparse.ArgumentParser(prog="sphere-opt", description="Spherical-robot dynamics and trajectory optimisation.",
                                 epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    for add in COMMANDS:
        add(sub)
    return ap


def _formats(text: str) -> tuple[str, ...]:
    from .io.plots.style import parse_formats

    try:
        return parse_formats(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def main(argv: list[str] | None = None) -> int:
    from . import interrupts

    interrupts.reset()  # a signal of an earlier call in this process is not this run's
    handlers = interrupts.install()
    try:
        return _run(argv)
    except KeyboardInterrupt as exc:  # from the first import on: a Ctrl-C is never a traceback
        why = interrupts.signal_name() or "SIGINT"
        return _fail(f"interrupted ({why}){f' {exc}' if str(exc) and str(exc) != why else ''}", 130)
    finally:
        interrupts.uninstall(handlers)


def _run(argv: list[str] | None) -> int:
    """Parse the command line and run its command; an error is one line and an exit status."""
    from .io.config import ConfigError
    from .io.guard import RunRefused

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, RunRefused) as exc:
        return _fail(exc, 2)
    except CLIError as exc:
        return _fail(exc, 1)
    except MemoryError:
        return _fail("out of memory (raise --max-memory only if the machine has the memory)", 1)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return _fail(f"{where}{exc.strerror or exc}", 1)
    except (ValueError, RuntimeError) as exc:
        return _fail(exc, 1)


def _fail(exc, code: int) -> int:
    text = str(exc).strip()
    line = text.splitlines()[0] if text else type(exc).__name__
    print(f"error: {line}", file=sys.stderr)
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""The ``solve``, ``validate``, ``schema`` and ``plot`` commands (their parsers are in :mod:`.parser`)."""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path

from ..core.errors import ConfigError, RunFailed, one_line
from ..core.metrics import peak_power_names


def _default_out(problem_path: str, solver: str) -> Path:
    return Path("out") / f"{Path(problem_path).stem}_{solver}"


def load_guess(folder: str | None, problem=None, solver: str | None = None):
    """The saved Result in ``folder`` (``--guess``), or None; a ConfigError when it cannot be read,
    or, given the ``problem`` and the ``solver`` it is to warm-start, when the solver takes no guess
    or the result is of another model."""
    if folder is None:
        return None
    from ..io.result import load_result
    from ..solvers import registry

    if solver is not None and not registry.get(solver).warm_start:
        raise ConfigError(f"--guess: solver {solver!r} takes no guess")
    try:
        guess = load_result(folder)
    except (ValueError, OSError) as exc:
        raise ConfigError(f"--guess {folder}: {one_line(exc)}") from None
    if problem is not None and guess.problem.model.name != problem.model.name:
        raise ConfigError(
            f"--guess {folder}: a result of model {guess.problem.model.name}, but {problem.name} "
            f"is on model {problem.model.name}"
        )
    return guess


@contextmanager
def executor_of(args) -> Iterator[None]:
    """The executor ``--jobs`` / ``--dask`` ask for, current in the block; one that cannot be
    had (no Dask scheduler at the address, no ``distributed``) is bad input."""
    from ..core import executors

    with ExitStack() as stack:
        try:
            stack.enter_context(executors.for_command(args))
        except ValueError as exc:
            raise ConfigError(one_line(exc)) from None
        yield


def seed_option(name: str, seed: int | None) -> dict | None:
    """The options change that ``--seed`` asks of solver ``name`` (None without --seed)."""
    if seed is None:
        return None
    from ..solvers import registry

    if "seed" not in registry.get(name).Options.model_fields:
        raise ConfigError(f"--seed: solver {name!r} has no seed (it is deterministic)")
    return {"seed": seed}


def checked_solver(problem, solver: str | None = None) -> str:
    """The solver to run (``--solver``, else the file's, else by kind); exit 2 when it does not
    apply to the problem."""
    from ..solvers import applicable_solver

    try:
        return applicable_solver(problem, solver)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def cmd_solve(args) -> int:
    from ..core import interrupts
    from ..io.config import load_problem
    from ..solvers import options_for, solve

    problem, cfg = load_problem(args.problem, args.set)
    if not args.quiet:
        for note in notes(problem, cfg):
            print(f"note: {note}", file=sys.stderr)
    name = checked_solver(problem, args.solver)
    out = Path(args.out) if args.out else _default_out(args.problem, name)
    options = options_for(problem, name, seed_option(name, args.seed))
    out = _prepare_run(args, problem, name, options, out)
    guess = load_guess(args.guess, problem, name)
    with interrupts.phase("solve"), executor_of(args):
        result = solve(problem, name, options, guess=guess, progress=not args.quiet, verbose=args.verbose)
    out = _save(args, result, out)
    if args.crosscheck and result.status != "interrupted":
        from ..studies.crosscheck.command import crosscheck_folder, summary_lines

        lines = summary_lines(crosscheck_folder(out, figures=not args.no_figures))
        if not args.quiet:
            print("\n".join(lines))
    m = result.replay_metrics or result.metrics
    keys = [
        k
        for k in (
            "objective",
            "final_time",
            "final_position",
            "distance",
            *peak_power_names(problem.model),
            "peak_power_sum",
            "boundary_error",
            "max_path_error",
            "max_path_error_pct",
            "energy_work_residual",
        )
        if k in m
    ]
    if not args.quiet:
        print(f"{problem.name} [{name}] {'ok' if result.success else 'FAILED'}: {result.message}")
        for k in keys:
            print(f"  {k:22s} {_fmt(m[k])}")
        from ..studies.compare import paper_figures

        for metric, unit, value in paper_figures(cfg.paper):  # the paper's figure beside ours, same quantity
            print(
                f"  paper {metric} {value:g} {unit}; ours {_fmt(m.get(metric))} {unit}"
                f"{'' if result.success else ' (flagged run: not a result)'}"
            )
        print(f"  wall time {result.stats.wall_time_s:.3f} s; results in {out}/")
    if result.status == "interrupted":
        print(f"error: {problem.name}: interrupted; the best result so far is in {out}/", file=sys.stderr)
        return 130
    if not result.success:
        raise RunFailed(f"{problem.name}: {name} failed: {result.message} (results written to {out}/)")
    return 0


def _prepare_run(args, problem, name, options, out: Path) -> Path:
    """Refuse, before solving, an unusable output folder or a run too large (exit status 2)."""
    from ..io.guard import Limits, check_output, check_size

    check_output(out, args.force)
    check_size(problem, name, options, Limits(args.max_memory, args.max_work))
    return out


def _save(args, result, out: Path) -> Path:
    """Save the result folder whole (no figures after an interrupt); returns where it went."""
    from ..core import interrupts
    from ..core.stats import Status

    if interrupts.requested() and result.status != "interrupted":  # came where the solver did not look
        result.status = Status.INTERRUPTED
        result.message = f"interrupted ({interrupts.signal_name()}) at the end of the run: {result.message}"
    interrupted = result.status == "interrupted"
    formats = tuple(dict.fromkeys(("png", *args.format)))  # the PNGs always, and what --format adds
    from ..io.result import save_result

    saved = save_result(result, out, figures=not (args.no_figures or interrupted), replace=args.force, formats=formats)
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


def notes(problem, cfg) -> list[str]:
    """What the file says that the problem means otherwise than it reads: a norm held at zero
    (the full model's ``v: 0``), which the problem writes on the norm's components."""
    from ..core.problem import zero_norms

    out = []
    for where, conds in (("initial", cfg.initial), ("terminal", cfg.terminal)):
        for q, parts in zero_norms(problem.model, conds).items():
            out.append(
                f"{where} {q}: 0 is solved as {', '.join(f'{c}: 0' for c in parts)}: on model "
                f"{problem.model.name} {q} is the norm of ({', '.join(parts)}), singular at 0"
            )
    return out


def cmd_validate(args) -> int:
    from ..io.config import load_problem
    from ..io.guard import check_size
    from ..solvers import options_for

    for p in args.problems:
        problem, cfg = load_problem(p, args.set)
        name = checked_solver(problem)
        check_size(problem, name, options_for(problem, name))
        for note in notes(problem, cfg):
            print(f"{p}: note: {note}", file=sys.stderr)
        print(f"{p}: ok ({cfg.kind}, model {problem.model.name}, solver {name})")
    return 0


def cmd_schema(args) -> int:
    from ..io.config import json_schema

    print(json.dumps(json_schema(), indent=2))
    return 0


def cmd_plot(args) -> int:
    from ..io.plots import save_figures
    from ..io.result import load_result

    try:
        result = load_result(args.folder)
    except ValueError as exc:
        raise ConfigError(one_line(exc)) from None
    out = Path(args.out) if args.out else Path(args.folder)
    out.mkdir(parents=True, exist_ok=True)
    files = save_figures(result, out)
    if not args.quiet:
        print(f"{len(files)} figures of {result.problem.name} [{result.solver}] written to {out}/")
    return 0

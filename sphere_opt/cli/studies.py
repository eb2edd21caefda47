"""The ``compare``, ``crosscheck`` and ``animate`` commands (their parsers are in :mod:`.parser`)."""

from __future__ import annotations

from pathlib import Path

from ..core.errors import ConfigError, RunFailed, one_line


def cmd_compare(args) -> int:
    """Print the table; exit status 1 when a solver asked for failed (the table names it)."""
    out = Path(args.out) if args.out else Path("out") / f"{Path(args.problem).stem}_compare"
    solvers = tuple(s.strip() for s in args.solvers.split(",")) if args.solvers else None
    say = None if args.quiet else (lambda line: print(line, flush=True))
    from ..io.guard import Limits
    from ..studies.compare import comparison_markdown, run_compare
    from .solve import executor_of

    with executor_of(args):
        comp = run_compare(
            args.problem,
            out,
            solvers,
            args.seed,
            say=say,
            crosscheck=args.crosscheck,
            limits=Limits(args.max_memory, args.max_work),
            force=args.force,
        )
    out = Path(comp["folder"])
    print(comparison_markdown(comp))
    print(f"written to {out}/")
    if comp["interrupted"]:
        ran = sum(r["status"] != "not run" for r in comp["rows"])
        raise KeyboardInterrupt(f"after {ran} of {len(comp['rows'])} solvers; the comparison of those run is in {out}/")
    from ..core import interrupts

    if interrupts.pending():  # a signal while the folder was renamed into place: it is complete
        raise KeyboardInterrupt(f"after the comparison was complete; it is in {out}/")
    failed = [r["solver"] for r in comp["rows"] if not r.get("success")]
    if failed:
        raise RunFailed(f"{comp['problem']}: {len(failed)} of {len(comp['rows'])} solvers failed: {', '.join(failed)}")
    return 0


def cmd_crosscheck(args) -> int:
    from ..studies.crosscheck.command import crosscheck_folder, summary_lines

    try:
        summary = crosscheck_folder(
            args.result_dir, args.tolerance, Path(args.out) if args.out else None, figures=not args.no_figures
        )
    except ModuleNotFoundError as exc:
        raise RunFailed(f"crosscheck needs MuJoCo: pip install 'sphere_opt[mujoco]' ({exc})") from None
    print("\n".join(summary_lines(summary)))
    if summary["ok"] is False:
        raise RunFailed(
            f"MuJoCo and the result differ by {summary['path_diff_max']:.3g} m (tolerance {args.tolerance:g} m)"
        )
    return 0


def cmd_animate(args) -> int:
    from ..io.animate import animate

    try:
        path = animate(args.folder, args.out, fps=args.fps, duration=args.duration, problem=args.problem)
    except ValueError as exc:  # a damaged folder, a film too long: bad input, as plot's
        raise ConfigError(one_line(exc)) from None
    print(f"written {path}")
    return 0

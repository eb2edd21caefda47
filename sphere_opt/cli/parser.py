"""Every argparse parser of the command line, one function per subcommand."""

from __future__ import annotations

import argparse
import math

from ..solvers import registry
from . import solve, studies, track

EXIT_CODES = """exit status:
  0    success
  1    the solver failed, the problem is infeasible, or the result did not replay
  2    bad input: an invalid problem file or command line, a run refused as too large,
       an output folder that cannot be used
  130  interrupted (SIGINT or SIGTERM); the result folder is then complete or absent

result folders: an existing non-empty folder is refused unless --force, which replaces it
whole. An interrupted run writes result.json (status "interrupted": the GA's best so far,
replayed, or IPOPT's last iterate, not replayed) and trajectory.csv, without figures."""


def _add_set(p) -> None:
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="override a problem-file entry, validated like the file; VALUE is YAML "
        "(e.g. --set collocation.intervals=50 --set bounds.tau=[-3,3]); repeatable",
    )


def _add_limits(p) -> None:
    """The size guard's ``--max-memory`` and ``--max-work`` (solve, and every run of compare)."""
    p.add_argument(
        "--max-memory",
        type=positive,
        default=4.0,
        metavar="GB",
        help="refuse a run estimated to hold more than this (default 4 GB)",
    )
    p.add_argument(
        "--max-work",
        type=positive,
        default=2e10,
        metavar="STEPS",
        help="refuse a run estimated to take more model steps than this (default 2e10)",
    )


def add_executor_arguments(parser) -> None:
    """The ``--jobs N`` / ``--dask ADDRESS`` options of a command, one or the other."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=positive_int, help="run independent starts/runs on N local processes")
    where.add_argument("--dask", metavar="ADDRESS", help="run them on a Dask cluster (scheduler address)")


def positive(text: str) -> float:
    """A positive, finite number, for argparse."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text}")
    return v


def _integer(text: str, least: int) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if v < least:
        raise argparse.ArgumentTypeError(f"must be at least {least}, got {text}")
    return v


def positive_int(text: str) -> int:
    """A whole number >= 1, for argparse."""
    return _integer(text, 1)


def seed(text: str) -> int:
    """A random seed: a whole number >= 0 (numpy's generators take no negative seed)."""
    return _integer(text, 0)


def _formats(text: str) -> tuple[str, ...]:
    from ..io.plots.style import parse_formats

    try:
        return parse_formats(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_solve_command(sub) -> None:
    s = sub.add_parser("solve", help="solve (or simulate) a problem file and write a result folder")
    s.add_argument("problem", help="problems/<name>.yaml")
    s.add_argument("--out", help="result folder (default out/<problem>_<solver>)")
    s.add_argument("--solver", choices=registry.names(), help="override the file's solver")
    _add_set(s)
    s.add_argument("--seed", type=seed, help="random seed of the solver (GA), instead of the file's")
    s.add_argument("--guess", metavar="FOLDER", help="warm-start from the result saved in FOLDER")
    talk = s.add_mutually_exclusive_group()
    talk.add_argument(
        "--verbose", action="store_true", help="IPOPT's own log (collocation); a table row per generation (GA)"
    )
    talk.add_argument("--quiet", action="store_true", help="no progress or summary")
    s.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    s.add_argument(
        "--format",
        type=_formats,
        default=("png",),
        metavar="FMT[,FMT]",
        help="figure formats, from png,pdf,svg (default png; the PNGs are always written)",
    )
    s.add_argument("--crosscheck", action="store_true", help="also replay the result in MuJoCo (sphere_opt[mujoco])")
    s.add_argument("--force", action="store_true", help="replace an existing result folder whole")
    _add_limits(s)
    add_executor_arguments(s)
    s.set_defaults(func=solve.cmd_solve)


def add_validate_command(sub) -> None:
    v = sub.add_parser("validate", help="check problem files without solving")
    v.add_argument("problems", nargs="+")
    _add_set(v)
    v.set_defaults(func=solve.cmd_validate)


def add_schema_command(sub) -> None:
    sc = sub.add_parser("schema", help="print the JSON Schema of problem files (every solver option included)")
    sc.set_defaults(func=solve.cmd_schema)


def add_plot_command(sub) -> None:
    p = sub.add_parser("plot", help="redraw the figures of a saved result folder")
    p.add_argument("folder", help="a result folder (written by solve)")
    p.add_argument("--out", help="where to write the figures (default: the folder itself)")
    p.add_argument("--quiet", action="store_true", help="no summary line")
    p.set_defaults(func=solve.cmd_plot)


def add_compare_command(sub) -> None:
    c = sub.add_parser("compare", help="run every applicable solver on a problem and tabulate them")
    c.add_argument("problem")
    c.add_argument("--out", help="folder (default out/<problem>_compare)")
    c.add_argument(
        "--solvers",
        help="comma-separated subset: labels (ga_paper, ga_large, hybrid) or solver "
        f"names ({', '.join(registry.names())})",
    )
    c.add_argument("--seed", type=seed, help="GA seed override")
    c.add_argument("--quiet", action="store_true", help="no progress lines")
    c.add_argument("--crosscheck", action="store_true", help="also replay every result in MuJoCo")
    c.add_argument("--force", action="store_true", help="replace an existing comparison folder whole")
    _add_limits(c)
    add_executor_arguments(c)
    c.set_defaults(func=studies.cmd_compare)


def add_crosscheck_command(sub) -> None:
    c = sub.add_parser("crosscheck", help="replay a result's torques in MuJoCo and compare")
    c.add_argument("result_dir", help="a result folder (result.json, trajectory.csv)")
    c.add_argument("--tolerance", type=positive, help="largest path difference [m] accepted; more exits with 1")
    c.add_argument("--out", help="folder for crosscheck.json and the figures (default RESULT_DIR)")
    c.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    c.set_defaults(func=studies.cmd_crosscheck)


def add_animate_command(sub) -> None:
    c = sub.add_parser("animate", help="animate a saved result folder (top and side views) as GIF or MP4")
    c.add_argument("folder", help="a result folder (trajectory.csv and result.json)")
    c.add_argument("--out", help="output file, .gif or .mp4 (default FOLDER/animation.gif)")
    c.add_argument("--fps", type=positive, default=15.0, help="frames per second (default 15)")
    c.add_argument("--duration", type=positive, help="length of the film [s] (default the motion's, within 2-20 s)")
    c.add_argument("--problem", help="the problem file, to draw its desired path")
    c.set_defaults(func=studies.cmd_animate)


def add_track_command(sub) -> None:
    from ..studies.tracking.controllers import CONTROLLERS

    c = sub.add_parser("track", help="run a saved plan in closed loop (TVLQR, NMPC or open loop) on a mismatched plant")
    c.add_argument("result_dir", help="a result folder (result.json, trajectory.csv): the plan")
    c.add_argument("--controller", choices=CONTROLLERS, default="tvlqr", help="the controller (default tvlqr)")
    c.add_argument("--plant", choices=("cvodes", "mujoco"), default="cvodes", help="the plant (default cvodes)")
    c.add_argument(
        "--mismatch",
        type=track.mismatch_item,
        action="append",
        default=[],
        metavar="NAME=FACTOR",
        help="scale a robot parameter in the plant (Mp, Ms, Rs, l, Is; mu: MuJoCo's ground friction); repeatable",
    )
    c.add_argument("--noise", type=float, default=0.0, metavar="SIGMA", help="measurement noise, SI units (default 0)")
    c.add_argument(
        "--push",
        type=track.push_item,
        metavar="T,FX,FY",
        help="a horizontal force [N] on the shell for 0.1 s from T [s]",
    )
    c.add_argument("--seed", type=seed, default=0, help="seed of the measurement noise (default 0)")
    c.add_argument("--rti", action="store_true", help="NMPC: one IPOPT iteration per step (real-time iteration)")
    c.add_argument("--out", help="folder for track.json and the figures (default RESULT_DIR/track)")
    c.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    c.set_defaults(func=track.cmd_track)


# The subcommands, in --help order: one function each, adding its parser to ``sub``.
COMMANDS = (
    add_solve_command,
    add_validate_command,
    add_schema_command,
    add_plot_command,
    add_compare_command,
    add_crosscheck_command,
    add_animate_command,
    add_track_command,
)


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    ap = argparse.ArgumentParser(
        prog="sphere-opt",
        description="Spherical-robot dynamics and trajectory optimisation.",
        epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    for add in COMMANDS:
        add(sub)
    return ap

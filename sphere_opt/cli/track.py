"""The ``track`` command: a saved plan run in closed loop (:mod:`sphere_opt.studies.tracking`);
its parser is ``add_track_command`` in :mod:`.parser`."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..core.errors import ConfigError, RunFailed

LINES = (
    ("max_path_error", "m"),
    ("rms_path_error", "m"),
    ("max_tracking_error", "m"),
    ("terminal_position_error", "m"),
    ("terminal_speed_error", "m/s"),
    ("peak_tau1", "N m"),
    ("peak_tau2", "N m"),
    ("time_saturated", "s"),
    ("step_time_median", "s"),
    ("step_time_p99", "s"),
    ("step_time_max", "s"),
    ("deadline_misses", ""),
    ("slip_max", "m/s"),
)


def mismatch_item(text: str) -> tuple[str, float]:
    """``NAME=FACTOR`` for argparse."""
    name, sep, value = text.partition("=")
    try:
        factor = float(value)
    except ValueError:
        factor = math.nan
    if not sep or not name or not (math.isfinite(factor) and factor > 0):
        raise argparse.ArgumentTypeError(f"expected NAME=FACTOR with a positive factor, got {text!r}")
    return name.strip(), factor


def push_item(text: str):
    """``T,FX,FY`` [s, N, N] for argparse."""
    from ..studies.tracking.run import Push

    parts = text.split(",")
    try:
        t, fx, fy = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected T,FX,FY (three numbers), got {text!r}") from None
    if not all(math.isfinite(v) for v in (t, fx, fy)) or t < 0:
        raise argparse.ArgumentTypeError(f"expected finite T >= 0, FX, FY, got {text!r}")
    return Push(t, fx, fy)


def cmd_track(args) -> int:
    from ..studies.tracking.folder import track

    mismatch = dict(args.mismatch)
    if len(mismatch) != len(args.mismatch):
        raise ConfigError("--mismatch: a parameter given twice")
    nmpc = {"rti": True} if args.rti else None
    try:
        res = track(
            args.result_dir,
            args.controller,
            args.plant,
            mismatch,
            args.noise,
            args.push,
            args.seed,
            Path(args.out) if args.out else None,
            figures=not args.no_figures,
            nmpc_options=nmpc,
        )
    except ModuleNotFoundError as exc:
        raise RunFailed(f"--plant mujoco needs MuJoCo: pip install 'sphere_opt[mujoco]' ({exc})") from None
    s = res.summary
    print(f"{s['problem']} [{s['solver']}] tracked by {s['controller']} on {s['plant']}, mismatch {s['mismatch']}")
    for k, unit in LINES:
        line = f"  {k:26s} {s[k]:.4g} {unit}".rstrip()
        if "open_loop" in s and k in s["open_loop"] and not k.startswith("step") and k != "deadline_misses":
            line += f"   (open loop {s['open_loop'][k]:.4g})"
        print(line)
    print(f"written to {res.folder}/")
    return 0

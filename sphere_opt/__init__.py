"""sphere_opt: dynamics and trajectory optimisation of a pendulum-driven spherical robot.

The library API in a few names::

    from sphere_opt import load_problem, save_result, solve
    problem, cfg = load_problem("problems/straight_power.yaml")
    result = solve(problem)               # the file's solver and settings, as the CLI
    result = solve(problem, "ga")         # or "polynomial", ...: the file's section for it
    save_result(result, "out/straight_power")  # load_result("out/straight_power") reads it back

Models (:func:`full_3d`, :func:`planar_exact`, :func:`planar_small_angle`), torque profiles
(:mod:`sphere_opt.core.torques`) and integrators (:mod:`sphere_opt.dynamics.simulate`) are usable on their own.
"""

from __future__ import annotations

__version__ = "0.1.0"

# The names below are imported on first use (PEP 562): ``python -m sphere_opt`` then installs its
# signal handler before the heavy imports (CasADi, pymoo, SciPy), so that a Ctrl-C during them
# is a one-line "interrupted" and exit 130, not a traceback.
_EXPORTS = {
    "ConfigError": "core.errors",
    "load_problem": "io.config",
    "Model": "models",
    "build_model": "models",
    "full_3d": "models",
    "planar_exact": "models",
    "planar_small_angle": "models",
    "RobotParams": "core.params",
    "Bounds": "core.problem",
    "Horizon": "core.problem",
    "Objective": "core.problem",
    "PathSpec": "core.problem",
    "Problem": "core.problem",
    "Result": "core.result",
    "load_result": "io.result",
    "save_result": "io.result",
    "RK4Rollout": "dynamics.simulate",
    "Trajectory": "core.trajectory",
    "simulate_cvodes": "dynamics.simulate",
    "Progress": "solvers",
    "solve": "solvers",
    "Stats": "core.stats",
    "Status": "core.stats",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    import importlib

    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    try:
        return importlib.import_module(f".{name}", __name__)  # a subpackage, e.g. sphere_opt.models
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{name}":
            raise
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None


def __dir__():
    return sorted({*globals(), *_EXPORTS})

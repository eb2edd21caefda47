"""sphere_opt: dynamics and trajectory optimisation of a pendulum-driven spherical robot.

The library API in five names::

    from sphere_opt import load_problem, solve
    problem, cfg = load_problem("problems/straight_power.yaml")
    result = solve(problem)               # the file's solver and settings, as the CLI
    result = solve(problem, "ga")         # or "polynomial", ...: the file's section for it
    result.save("out/straight_power")     # Result.load("out/straight_power") reads it back

Models (:func:`full_3d`, :func:`planar_exact`, :func:`planar_small_angle`), torque profiles
(:mod:`sphere_opt.core.torques`) and integrators (:mod:`sphere_opt.dynamics.simulate`) are usable on their own.
"""
from __future__ import annotations

__version__ = "0.1.0"

from .io.config import ConfigError, load_problem
from .models import Model, build_model, full_3d, planar_exact, planar_small_angle
from .core.params import RobotParams
from .core.problem import Bounds, Horizon, Objective, PathSpec, Problem
from .io.result import Result
from .dynamics.simulate import RK4Rollout, Trajectory, simulate_cvodes
from .solvers import Progress, solve
from .core.stats import Stats, Status

__all__ = [
    "Bounds", "ConfigError", "Horizon", "Model", "Objective", "PathSpec", "Problem", "Progress", "RK4Rollout",
    "Result", "RobotParams", "Stats", "Status", "Trajectory", "build_model", "full_3d", "load_problem", "planar_exact",
    "planar_small_angle", "simulate_cvodes", "solve",
]

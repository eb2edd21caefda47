"""A motion's report against a problem, with what several metrics read computed once.

``Motion(problem, rep, t)``: ``rep`` the report quantities (arrays (n,), or (B, n) for a batch of
B motions), ``t`` their times (n,) or (B, n) [s]. The path error and its RMS, the swept
angle, the motors' peak powers, the problem's constraints and their violations are computed on
first use and kept, so that the metrics, the objective terms, the constraints and the GA's
fitness of one batch share them.
"""
from __future__ import annotations

from collections.abc import Mapping
from functools import cached_property

import numpy as np

from .constraints import Constraint, problem_constraints
from .problem import Problem


class Motion:
    def __init__(self, problem: Problem, rep: Mapping[str, np.ndarray], t: np.ndarray) -> None:
        self.problem, self.rep, self.t = problem, rep, t

    def integral(self, y: np.ndarray) -> np.ndarray:
        """Trapezoid integral of samples ``y`` over t (last axis)."""
        t = self.t
        out: np.ndarray = np.sum(0.5 * (y[..., 1:] + y[..., :-1]) * np.diff(t, axis=-1), axis=-1)
        return out

    @cached_property
    def path_error(self) -> np.ndarray | None:
        """Path error at every sample [m], shape like rep['x'], or None without a path."""
        spec = self.problem.path
        if spec is None:
            return None
        x, y = self.rep["x"], self.rep["y"]
        if spec.error == "reference":
            xr, yr = spec.path.reference(self.t, self.t[..., -1:])
            err: np.ndarray = np.hypot(x - xr, y - yr)
            return err
        dist: np.ndarray = spec.path.distance(x, y)
        return dist

    @cached_property
    def rms_path_error(self) -> np.ndarray | None:
        """RMS over time of the path error [m], or None without a path."""
        err = self.path_error
        return None if err is None else np.sqrt(self.integral(err**2) / self.t[..., -1])

    @cached_property
    def motor_peaks(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(max |P1|, max |P2|, max |P1| + |P2|) over t [W]."""
        p1, p2 = np.abs(self.rep["power1"]), np.abs(self.rep["power2"])
        return p1.max(axis=-1), p2.max(axis=-1), (p1 + p2).max(axis=-1)

    def peak_power(self, mode: str) -> np.ndarray:
        """max over t of |P1| + |P2| (``sum``) or of max(|P1|, |P2|) (``each``) [W]."""
        p1, p2, psum = self.motor_peaks
        return psum if mode == "sum" else np.maximum(p1, p2)

    @cached_property
    def swept_angle(self) -> np.ndarray | None:
        """Polar angle swept about the path's centre [rad], or None (no path, or one that sweeps nothing)."""
        spec = self.problem.path
        return None if spec is None else spec.path.swept_angle(self.rep["x"], self.rep["y"])

    @cached_property
    def constraints(self) -> tuple[Constraint, ...]:
        """The problem's constraints (:func:`sphere_opt.core.constraints.problem_constraints`)."""
        return problem_constraints(self.problem)

    @cached_property
    def violations(self) -> dict[str, np.ndarray]:
        """The problem's constraint violations, by constraint name."""
        return {c.name: c.violation(self) for c in self.constraints}

"""A motion's report against a problem, with what several metrics read computed once.

``Motion(problem, rep, t)``: ``rep`` the report quantities (arrays (n,), or (B, n) for a batch of
B motions), ``t`` their times (n,) or (B, n) [s]. The path error and its RMS, the swept
angle, the motors' peak powers, the problem's constraints and their violations are computed on
first use and kept, so that the metrics, the objective terms, the constraints and the GA's
fitness of one batch share them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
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

    def motor_sum(self, quantity: str, f: Callable[[np.ndarray], np.ndarray] = np.asarray) -> np.ndarray:
        """f(motor's ``quantity``: ``torque``, ``power`` or ``rate``) summed over the model's
        motors, in their order, at every sample: e.g. ``motor_sum("power", np.abs)`` is
        |P1| + |P2| + ... [W]."""
        total = np.zeros_like(np.asarray(self.rep["x"], dtype=float))
        for k, m in enumerate(self.problem.model.motors):
            v = f(np.asarray(self.rep[getattr(m, quantity)], dtype=float))
            total = v if k == 0 else total + v  # the first as it is: a sum of one motor is its value, bit for bit
        return total

    @cached_property
    def motor_peaks(self) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """({motor's power name: max over t of |P|}, max over t of the sum of |P| over the
        motors) [W]."""
        each = {m.power: np.abs(self.rep[m.power]).max(axis=-1) for m in self.problem.model.motors}
        return each, self.motor_sum("power", np.abs).max(axis=-1)

    def peak_power(self, mode: str) -> np.ndarray:
        """max over t of the summed |P_i| (``sum``) or of max over motors of |P_i| (``each``) [W]."""
        each, total = self.motor_peaks
        return total if mode == "sum" else np.maximum.reduce(list(each.values()))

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

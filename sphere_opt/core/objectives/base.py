"""What an objective term is: one object with its name, unit, NumPy value and NLP form.

A term is written once and read by every solver:

* ``metric(motion, objective)``: its value from a motion's report (:class:`~sphere_opt.core.motion.Motion`,
  arrays (n,) or (B, n) on times t), the number every solver reports (``sphere_opt.core.metrics``);
* ``form(objective)``: how an NLP (collocation, shooting) carries it, one of :data:`FORMS`:

  - ``time``: the final time T itself;
  - ``peak``: max over t of the rows ``peak_rows(objective, q, e)`` - an epigraph variable e
    (one copy per interval, chained) with those rows <= 0 at every path point, e the value;
  - ``integral``: the integral over [0, T] of ``integrand(objective, q)`` (quadrature);
  - ``rms``: sqrt((1/T) integral of ``integrand``) (a single rms term is minimised through its
    mean square, which has the same minimiser);
  - ``abs_integral``: the integral of sum_i |a_i|, a = ``abs_rows(objective, q)``, through slack
    variables sigma_i >= |a_i| at the quadrature points (rows sigma - a >= 0 and sigma + a >= 0):
    at a minimiser with a positive weight every sigma_i = |a_i|, so the value is the integral of
    |a| itself, with no smoothing of the absolute value.

``q`` is the point namespace of the NLP (:class:`PointQuantities`): the CasADi quantities at one
point (or a row of points). ``options``: the term's own settings, fields of the problem's
``Objective`` next to its weight (e.g. ``peak_power_mode``), each ``(name, choices, default)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..types import Sym

if TYPE_CHECKING:
    from ...models.base import Model
    from ..motion import Motion
    from ..problem import Objective

FORMS = ("time", "peak", "integral", "rms", "abs_integral")


@dataclass
class PointQuantities:
    """CasADi quantities at a point (columns: one per point): power (nu, .) [W] the motor
    powers, u (nu, .) [N m] the torques, err2 the squared path error [m^2], errs the signed
    path error [m] (0 unless ``signed``), signed: whether errs is the error's smooth signed form;
    x (nx, .) the state and angles (report name -> (1, .)) [rad] where the NLP provides them."""

    power: Sym
    u: Sym
    err2: Sym
    errs: Sym
    signed: bool
    x: Sym = None
    angles: dict[str, Sym] | None = None
    _contact: tuple[Sym, Sym] | None = None

    def contact(self, model: Model) -> tuple[Sym, Sym]:
        """(N, F_t) of ``model.contact`` at the point, computed once per point."""
        if self._contact is None:
            self._contact = cast("tuple[Sym, Sym]", model.contact(self.x, self.u))  # two outputs
        return self._contact


def sum_combinations(power: Sym) -> Sym:
    """Rows whose max over the rows is |P1| + |P2|: the four +-P1 +-P2 (shape (4, n) from power
    (2, n)); for one motor +-P1. Smooth, so that a cap or an epigraph on |P1| + |P2| is smooth."""
    if power.shape[0] == 1:
        return ca.vertcat(power, -power)
    p1, p2 = power[0, :], power[1, :]
    return ca.vertcat(p1 + p2, p1 - p2, -p1 + p2, -p1 - p2)


@dataclass(frozen=True)
class ObjectiveTerm:
    """An objective term (module docstring). name: its key (objective weight, metric, NLP term);
    unit: of its value; needs_path: defined only on a problem with a path; options: its own
    settings ``(name, choices, default)``; quadrature: ``integral`` (int dt) or ``mean``
    ((1/T) int dt) when the NLP accumulates the quadrature of its ``integrand`` (reported, and
    the objective of the ``integral`` and ``rms`` forms), else None; rank: the place of a peak
    term's rows among a path point's rows (next to the constraints' ``rank``, so that the rows
    keep their order)."""

    name: str
    unit: str
    description: str
    needs_path: bool = False
    options: tuple[tuple[str, tuple[str, ...], str], ...] = ()
    quadrature: str | None = None
    rank: int = 0

    def metric(self, motion: Motion, objective: Objective) -> np.ndarray:
        """Value of the term on a motion (shape () or (B,)), in ``unit``."""
        raise NotImplementedError

    def form(self, objective: Objective) -> str:
        """How an NLP carries the term (one of :data:`FORMS`)."""
        raise NotImplementedError

    def epigraph_start(self, objective: Objective, power: NDArray[np.float64]) -> float:
        """``peak`` form: the epigraph variable's starting value, from the motor powers (nu, n) [W]
        of the initial guess at the NLP's columns (default 1, above any small peak)."""
        return 1.0

    def epigraph_level(self, objective: Objective, signed: bool, excess: float) -> float:
        """``peak`` form: the epigraph variable at which its rows just hold, from ``excess``, the
        rows' largest excess over their bounds with e = 0 (default: the excess itself, rows
        linear in e); ``signed``: whether the path error has its signed form."""
        return excess

    def slack_start(self, objective: Objective, power: NDArray[np.float64]) -> NDArray[np.float64]:
        """``abs_integral`` form: the slacks' starting values (n_abs, n) from the motor powers
        (nu, n) of the initial guess at the collocation points (default |a| there)."""
        raise NotImplementedError

    def peak_rows(self, objective: Objective, q: PointQuantities, e: Sym) -> tuple[Sym, Any, Any]:
        """``peak`` form: (rows, lo, hi) at a point with epigraph variable e; lo <= rows <= hi
        holds exactly when the peaked quantity at the point is at most e."""
        raise NotImplementedError

    def integrand(self, objective: Objective, q: PointQuantities) -> Sym:
        """``integral`` and ``rms`` forms: the integrand at a point."""
        raise NotImplementedError

    def abs_rows(self, objective: Objective, q: PointQuantities) -> Sym:
        """``abs_integral`` form: the quantities a whose |a_i| summed is the integrand."""
        raise NotImplementedError

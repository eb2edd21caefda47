"""The `Model` type: named CasADi Functions of one robot model, plus labels and units, and what
callers would otherwise derive by hand from the model's physics (its motors, its steady
conditions, the state from position and speed, the reference motion of an initial guess, the
embedding of its motion into the full 3-D model, its plot groups).

A model is one file in this package: a subclass of :class:`Model` that fills the fields and
implements the three methods :meth:`Model.state_from`, :meth:`Model.reference_motion` and
:meth:`Model.to_full_3d`, declares the quantities ``state_from`` accepts as the class's
:attr:`Model.state_fields` (data, read by the problem-file schema without building the model),
and a factory ``f(params) -> Model``, registered with its class in ``MODELS``
(``models/__init__.py``). Nothing outside ``models/`` branches on the kind of model.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, ClassVar

import casadi as ca
import numpy as np

from ..core.params import RobotParams
from ..core.types import Sym
from .rolling import travel_distance, travel_time

if TYPE_CHECKING:
    from ..core.problem import PathSpec

TimeFunction = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Motor:
    """One motor, by the report names of its torque [N m], power [W] and joint rate [rad/s]."""

    torque: str
    power: str
    rate: str


@dataclass(frozen=True)
class PlotGroup:
    """One panel of the angles-and-rates figure: quantities (report or state names) drawn
    together, all in the same unit, and a caption saying what they show."""

    names: tuple[str, ...]
    caption: str


@dataclass(frozen=True)
class StateField:
    """One physical quantity of an initial state (an ``initial_state`` key of problem files).

    Attributes:
        name: the key.
        size: 1 for a scalar, n for a vector of n entries (given as a list).
        unit: its unit (``m``, ``rad``, ``m/s``, ``rad/s``).
        description: what it is, for the JSON schema.
    """

    name: str
    size: int
    unit: str
    description: str


@dataclass(frozen=True)
class ModelEntry:
    """A registered model: its class (for the :attr:`Model.state_fields` of problem files,
    without building it) and its factory ``build(params) -> Model``."""

    kind: type[Model]
    build: Callable[[RobotParams | None], Model]


@dataclass(frozen=True)
class Model:
    """A robot model as named CasADi Functions.

    Every Function has named inputs and outputs:

    * ``ode``: ``(x[nx], u[nu]) -> (xdot[nx])``, explicit right-hand side.
    * ``implicit``: ``(x[nx], u[nu], xdot[nx]) -> (res[nx])``; zero on the dynamics. For the full
      model this is Kane's ``M(q) udot - f(q, u, tau)`` stacked under the kinematics, with no
      symbolic solve inside, which is smaller than ``ode``.
    * ``energy``: ``(x) -> (E)``, total mechanical energy [J] (potential zero at the shell centre).
    * ``power``: ``(x, u) -> (power[nu])``, each motor's mechanical power [W].
    * ``report``: ``(x, u) -> (one output per name in ``report_names``)``, scalars used in tables
      and CSV files (position, Euler angles, joint angles and rates, torques, powers, ...).
    * ``contact``: ``(x, u) -> (N, F_t[2])``, the force the ground must supply at the contact
      point [N]: the normal force N (along world z) and the tangential force F_t = (Fx, Fy)
      (world x, y; Fy = 0 for the planar models), from the total momentum balance
      ``N k + F_t - (Ms + Mp) g k = dp/dt`` with the model's own accelerations
      (:func:`contact_forces`). The report carries them too, as ``contact_N``,
      ``contact_Fx`` and ``contact_Fy``.

    Attributes:
        name: model identifier (``full_3d``, ``planar_exact``, ``planar_small_angle``).
        params: the robot parameters the Functions were built with.
        state_names, state_units, control_names, control_units: labels, one per entry.
        report_names: names of the ``report`` outputs, in order.
        motors: the motors, in control order (one :class:`Motor` per control).
        ground: report names of the shell centre's ground position: ``("x",)`` for a model
            that rolls along a line, ``("x", "y")`` for one that moves in the plane.
        steady: report quantities that vanish when the robot rolls on steadily with the motors
            idle (the ``steady_arrival`` conditions).
        position_scale: the states that measure how far the robot has travelled, each with the
            metres one unit of it stands for (``{"x": 1, "y": 1}``; ``{"phi": Rs}`` when
            x = -Rs phi).
        guard_angle: the report angle whose +-90 deg makes the model singular (the transcriptions'
            ``xi_guard`` bounds it), or None.
        unwrap: report angles that wrap at +-pi and are unwrapped in trajectories.
        dynamics_form: the collocation form that suits the model by default: ``explicit`` (the
            ODE) or ``implicit`` (the residual, smaller when the ODE hides a symbolic solve).
        torque_profile: the torque profile the GA and shooting use by default
            (``cubic_spline`` or ``three_piece``).
        plot_groups: the panels of the angles-and-rates figure.
        quat_slice: where the attitude quaternion sits in the state, or None.
        replay_method: the CVODES method that suits the model's motions (``bdf`` or ``adams``,
            ``dynamics.simulate.CVODES_METHODS``), the collocation replay's default: ``adams``
            where it was measured as accurate as BDF at the same tolerances and cheaper (the
            planar models), ``bdf`` otherwise.
        norms: report quantities that are the Euclidean norm of others (``{"v": ("vx", "vy")}``):
            a condition "norm = 0" is written on the components, whose gradients are regular there.
        state_fields: (class attribute) the quantities :meth:`state_from` accepts.
    """

    state_fields: ClassVar[tuple[StateField, ...]] = ()

    name: str
    params: RobotParams
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    control_names: tuple[str, ...]
    control_units: tuple[str, ...]
    ode: ca.Function
    implicit: ca.Function
    energy: ca.Function
    power: ca.Function
    report: ca.Function
    report_names: tuple[str, ...]
    contact: ca.Function
    motors: tuple[Motor, ...]
    ground: tuple[str, ...]
    steady: Mapping[str, float]
    position_scale: Mapping[str, float]
    guard_angle: str | None
    unwrap: tuple[str, ...]
    dynamics_form: str
    torque_profile: str
    plot_groups: tuple[PlotGroup, ...]
    quat_slice: slice | None = None
    replay_method: str = "bdf"
    norms: Mapping[str, tuple[str, ...]] = field(default_factory=dict)

    @property
    def nx(self) -> int:
        return len(self.state_names)

    @property
    def nu(self) -> int:
        return len(self.control_names)

    @property
    def state_keys(self) -> frozenset[str]:
        """The names of the quantities :meth:`state_from` accepts (:attr:`state_fields`)."""
        return frozenset(f.name for f in self.state_fields)

    def state_from(self, spec: Mapping[str, object]) -> np.ndarray:
        """The state (nx,) from physical quantities (position, speed, angles, rates; one of
        :attr:`state_keys` each); missing ones are zero (at rest, pendulum down).

        Raises:
            ValueError: on a key the model lacks, or values that break its constraints.
        """
        raise NotImplementedError

    def reference_motion(
        self, x0: np.ndarray, T: float, terminal: Mapping[str, float], path: PathSpec | None
    ) -> tuple[TimeFunction, TimeFunction]:
        """A smooth, kinematically consistent motion from the state ``x0`` (nx,) over [0, T] [s]
        towards the ``terminal`` report conditions or along ``path``, for an initial guess.

        Returns:
            ``(x(t), u(t))``: functions of times t (n,) giving states (nx, n) and torques (nu, n).
        """
        raise NotImplementedError

    def to_full_3d(self, columns: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """This model's motion as the full 3-D model's: from report columns (each (n,)) to those
        of the full model's x, y, phi, theta, psi, lam, xi, wx, wy, wz, lam_dot, xi_dot, tau1,
        tau2 (each (n,)) that follow from the columns given, for cross-checks against engines
        that simulate the full robot."""
        raise NotImplementedError

    @cached_property
    def fastest_mode_hz(self) -> float:
        """The frequency [Hz] of the model's fastest oscillation about rest: the largest imaginary
        part of the eigenvalues of d(ode)/dx at rest (:meth:`state_from` of nothing, torques
        zero), over 2 pi; on Table 1's robot the pendulum's pitch swing, 0.94 Hz. 0 when the
        linearisation has no oscillating mode."""
        X, U = ca.SX.sym("x", self.nx), ca.SX.sym("u", self.nu)
        jac = ca.Function("ode_jacobian", [X, U], [ca.jacobian(self.ode(x=X, u=U)["xdot"], X)])
        A = np.asarray(jac(self.state_from({}), np.zeros(self.nu)), dtype=float)
        return float(np.max(np.abs(np.linalg.eigvals(A).imag), initial=0.0) / (2 * np.pi))

    def travel_time(
        self, x0: np.ndarray, terminal: Mapping[str, float], path: PathSpec | None, tau_max: float
    ) -> float:
        """An estimate [s] of how long the motion from the state ``x0`` (nx,) to the ``terminal``
        position, or along ``path``, takes with torques up to ``tau_max`` [N m]: its distance
        (:func:`rolling.travel_distance`) at the speed of a quintic rest-to-rest time law at the
        quasi-static rolling's acceleration (:func:`rolling.travel_time`); a free horizon's
        starting value when the file gives none. 0 for no distance."""
        rep = self.evaluate_report(np.asarray(x0, dtype=float)[:, None], np.zeros((self.nu, 1)))
        start = np.array([float(rep[q][0]) if q in rep else 0.0 for q in ("x", "y")])
        return travel_time(self.params, travel_distance(start, terminal, path), tau_max)

    def index(self, state: str) -> int:
        """Index of a named state."""
        return self.state_names.index(state)

    def evaluate_report(self, X: np.ndarray, U: np.ndarray) -> dict[str, np.ndarray]:
        """Report outputs along a trajectory.

        Args:
            X: states, shape (nx, n).
            U: controls, shape (nu, n).
        Returns:
            dict name -> array of shape (n,).
        """
        F = self.report.map(X.shape[1])
        out = F(x=X, u=U)
        return {k: np.asarray(out[k]).ravel() for k in self.report_names}

    def normalize_state(self, x: np.ndarray) -> np.ndarray:
        """Project states (nx,) or (nx, n) onto the model's manifold (unit attitude quaternion)."""
        x = np.array(x, dtype=float)
        if self.quat_slice is not None:
            q = x[self.quat_slice]
            x[self.quat_slice] = q / np.linalg.norm(q, axis=0)
        return x


def check_state_keys(model: Model, spec: Mapping[str, object]) -> None:
    """Raise ValueError naming the first key of ``spec`` that is not in ``model.state_keys``."""
    bad = sorted(set(spec) - model.state_keys)
    if bad:
        raise ValueError(f"{bad[0]!r} is not a state quantity of model {model.name}; use {sorted(model.state_keys)}")


def named_function(name: str, inputs: dict[str, ca.SX], outputs: dict[str, ca.SX]) -> ca.Function:
    """A CasADi Function with named inputs and outputs, built from dicts (order preserved).

    An output may share a name with an input (``report`` has input state ``x`` and output
    position ``x``); calls by keyword keep inputs and outputs apart.
    """
    return ca.Function(
        name,
        list(inputs.values()),
        list(outputs.values()),
        list(inputs),
        list(outputs),
        {"allow_duplicate_io_names": True},
    )


def contact_forces(p: RobotParams, x: ca.SX, ode: ca.SX, momentum: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(N, F_t[2]) [N] the ground supplies, from the total linear momentum ``momentum`` (3,)
    [kg m/s] of shell and pendulum (world axes, a function of the state ``x``) and the model's
    state derivative ``ode``: N k + F_t = dp/dt + (Ms + Mp) g k."""
    F = ca.jtimes(momentum, x, ode) + ca.vertcat(0, 0, (p.Ms + p.Mp) * p.g)
    return F[2], F[0:2]


def contact_report(N: ca.SX, F_t: ca.SX) -> dict[str, ca.SX]:
    """The report entries of the contact force: contact_N, contact_Fx, contact_Fy [N]."""
    return {"contact_N": N, "contact_Fx": F_t[0], "contact_Fy": F_t[1]}


def model_functions(
    x: Sym,
    u: Sym,
    xdot: Sym,
    ode: Sym,
    implicit: Sym,
    energy: Sym,
    power: Sym,
    report: dict[str, Sym],
    contact: tuple[ca.SX, ca.SX],
) -> dict[str, Any]:
    """The six named Functions of a :class:`Model` from its symbolic expressions."""
    return {
        "contact": named_function("contact", {"x": x, "u": u}, {"N": contact[0], "F_t": contact[1]}),
        "ode": named_function("ode", {"x": x, "u": u}, {"xdot": ode}),
        "implicit": named_function("implicit", {"x": x, "u": u, "xdot": xdot}, {"res": implicit}),
        "energy": named_function("energy", {"x": x}, {"E": energy}),
        "power": named_function("power", {"x": x, "u": u}, {"power": power}),
        "report": named_function("report", {"x": x, "u": u}, report),
        "report_names": tuple(report),
    }

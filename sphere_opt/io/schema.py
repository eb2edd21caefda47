"""The schema of a problem file: pydantic models of its sections, every float :data:`Finite`.

Unknown keys, wrong types and out-of-range values are validation errors; :mod:`sphere_opt.io.config`
turns them into one-line ConfigErrors. The initial-state keys come from the models
(:func:`initial_state_cfg`), the objective's weights from the objective registry, the solver
sections from the solver registry (:func:`problem_cfg_model`). ``python -m sphere_opt schema``
prints the JSON Schema.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, create_model, model_validator

from ..core import objectives
from ..core.problem import duration, physical, within
from ..models import MODELS, ModelEntry, StateField

# every number of a file within the problem's limits (sphere_opt.core.problem: LIMIT, LEAST, T_LEAST)
Finite = Annotated[float, Field(allow_inf_nan=False), AfterValidator(within)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False), AfterValidator(within)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False), AfterValidator(within)]
Physical = Annotated[float, Field(gt=0, allow_inf_nan=False), AfterValidator(physical)]  # a length, mass, ...
Duration = Annotated[float, Field(gt=0, allow_inf_nan=False), AfterValidator(duration)]  # a horizon [s]


class Strict(BaseModel):
    # allow_inf_nan: every float of the file finite, also one a field declares as a plain float
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class ModelCfg(Strict):
    # the registry's names, known only at import: a Literal mypy cannot read
    name: Literal[tuple(MODELS)] = Field(  # type: ignore[valid-type]
        description="the model (the model registry is the one list of names)"
    )
    params: dict[Literal["Ms", "Mp", "Is", "Rs", "l", "g"], Physical] = Field(
        {},
        description="robot parameters replacing Table 1's: masses Ms, Mp [kg], inertia Is [kg m^2], shell radius "
        "Rs and pendulum length l [m], gravity g [m/s^2] (units per key)",
    )


def initial_state_cfg(models: Mapping[str, ModelEntry]) -> type[Strict]:
    """The schema of ``initial_state``: every quantity some model's :attr:`Model.state_fields`
    declares (a number, or a list of ``size`` numbers), each optional; which model takes which
    is checked on conversion (:meth:`Model.state_from`). A key two models declare with
    different sizes or units is a TypeError."""
    merged: dict[str, tuple[StateField, dict[str, list[str]]]] = {}
    for name, entry in models.items():
        for f in entry.kind.state_fields:
            first, uses = merged.setdefault(f.name, (f, {}))
            if (f.size, f.unit) != (first.size, first.unit):
                raise TypeError(
                    f"state quantity {f.name!r}: {name} declares size {f.size} [{f.unit}], "
                    f"another model size {first.size} [{first.unit}]"
                )
            uses.setdefault(f.description, []).append(name)
    fields = {}
    for key, (f, uses) in merged.items():
        kind = Finite if f.size == 1 else tuple[(Finite,) * f.size]  # type: ignore[misc]  # n floats, n at import
        text = "; ".join(f"{d} ({', '.join(names)})" for d, names in uses.items())
        fields[key] = (kind | None, Field(None, description=f"[{f.unit}] {text}"))
    return create_model(
        "InitialStateCfg",
        __base__=Strict,
        __doc__=(  # type: ignore[call-overload]
            "Initial state: the quantities of the chosen model (see each field). Everything missing "
            "defaults to rest with the pendulum down."
        ),
        **fields,
    )


if TYPE_CHECKING:  # the models built with create_model, as the type checker sees them (fields known at run time)

    class InitialStateCfg(Strict):
        def __getattr__(self, name: str) -> Any: ...
else:
    InitialStateCfg = initial_state_cfg(MODELS)


class ConstantCfg(Strict):
    type: Literal["constant"] = Field(description="tau(t) = value")
    value: Finite = Field(description="the torque [N m]")


class SineCfg(Strict):
    type: Literal["sine"] = Field(description="tau(t) = amplitude sin(omega t + phase) + offset")
    amplitude: Finite = Field(description="amplitude [N m]")
    omega: Finite = Field(description="angular frequency [rad/s]")
    phase: Finite = Field(0.0, description="phase [rad]")
    offset: Finite = Field(0.0, description="offset [N m]")


class ThreePieceCfg(Strict):
    type: Literal["three_piece"] = Field(
        description="the paper's spline (Fig. 11): degrees 2, 4, 2 on [0, t1], "
        "[t1, t2], [t2, T], through (0, M0), (t1, M1), (t2, M2), (T, Mf), "
        "C2, zero slope at 0; needs 0 < t1 < t2 < T"
    )
    M0: Finite = Field(description="torque at t = 0 [N m]")
    t1: Positive = Field(description="first knot time [s]")
    M1: Finite = Field(description="torque at t1 [N m]")
    t2: Positive = Field(description="second knot time [s]")
    M2: Finite = Field(description="torque at t2 [N m]")
    Mf: Finite = Field(description="torque at T [N m]")


class CubicSplineCfg(Strict):
    type: Literal["cubic_spline"] = Field(description="natural cubic spline through equally spaced knots on [0, T]")
    values: list[Finite] = Field(min_length=2, description="the knot values, at least 2 [N m]")


class SamplesCfg(Strict):
    type: Literal["samples"] = Field(description="interpolated samples at fixed times, constant outside them")
    times: list[Finite] | None = Field(None, description="sample times (with values; or csv) [s]")
    values: list[Finite] | None = Field(None, description="sample torques [N m]")
    csv: str | None = Field(None, description="a CSV file of times and values, relative to the problem file")
    hold: Literal["linear", "previous"] = Field(
        "linear", description="linear interpolation, or previous: each value held until the next time"
    )

    @model_validator(mode="after")
    def _one_source(self):
        if (self.csv is None) == (self.times is None or self.values is None):
            raise ValueError("give either csv, or both times and values")
        if self.times is not None and len(self.times) != len(self.values):
            raise ValueError("times and values must have the same length")
        return self


TorqueCfg = Annotated[ConstantCfg | SineCfg | ThreePieceCfg | CubicSplineCfg | SamplesCfg, Field(discriminator="type")]


class HorizonCfg(Strict):
    T: Duration | None = Field(None, description="the final time of a fixed horizon [s]")
    free: bool = Field(False, description="the final time is a decision variable in [T_min, T_max]")
    T_min: Duration | None = Field(None, description="free horizon: least final time (null: a tenth of T_max) [s]")
    T_max: Duration | None = Field(None, description="free horizon: largest final time [s]")
    guess: Duration | None = Field(
        None,
        description="free horizon: the final time of the initial guess (null: the distance to go, to the "
        "terminal position or along the path, at the speed of a quintic rest-to-rest motion at the "
        "torque bound's quasi-static acceleration, within [T_min, T_max]) [s]",
    )

    @model_validator(mode="after")
    def _check(self):
        if not self.free:
            if self.T is None:
                raise ValueError("a fixed horizon needs T")
        else:
            if self.T_max is None or (self.T_min is not None and not self.T_min < self.T_max):
                raise ValueError("a free horizon needs T_max, and T_min < T_max")
        return self


class BoundsCfg(Strict):
    tau: tuple[Finite, Finite] = Field((-6.0, 6.0), description="(lo, hi) on every motor's torque [N m]")
    tau_rate: Positive | None = Field(None, description="slew limit |dtau/dt| on every motor (null: none) [N m/s]")
    angles: dict[Literal["alpha", "lam", "xi"], tuple[Finite, Finite]] = Field(
        {}, description="(lo, hi) bounds on joint angles by name [rad]"
    )
    power: Positive | None = Field(None, description="cap on each motor's |P_i| at every point (null: none) [W]")
    power_sum: Positive | None = Field(None, description="cap on |P1| + |P2| at every point (null: none) [W]")
    friction: Positive | None = Field(
        None, description="ground friction coefficient mu: |F_t| <= mu N throughout (null: unconstrained) [-]"
    )

    @model_validator(mode="after")
    def _order(self):
        if not self.tau[0] < self.tau[1]:
            raise ValueError(f"tau bounds must satisfy lo < hi, got {list(self.tau)}")
        for k, (lo, hi) in self.angles.items():
            if not lo < hi:
                raise ValueError(f"angle bounds for {k} must satisfy lo < hi")
        return self


class PathCfg(Strict):
    """The path to follow on the ground; which keys a path type takes is said in each field."""

    type: Literal["circle", "line", "polyline", "figure8", "spline", "csv"] = Field(
        description="circle; line (2 points) or polyline; figure8 (the lemniscate of Bernoulli); spline (C2 cubic "
        "through at least 4 points); csv (points read from a file)"
    )
    center: tuple[Finite, Finite] | None = Field(
        None, description="circle: its centre; figure8: its crossing point (default: the robot's start) [m]"
    )
    radius: Physical | None = Field(None, description="circle: its radius [m]")
    a: Physical | None = Field(None, description="figure8: half-width a; it spans 2a by a / sqrt 2 [m]")
    rotation: Finite = Field(0.0, description="figure8: turned by this angle [rad]")
    csv: str | None = Field(None, description="csv: the file of x, y samples in m, relative to the problem file")
    smooth: bool = Field(False, description="csv: join the samples by a C2 spline, not straight segments")
    direction: Literal["ccw", "cw"] = Field("ccw", description="circle: its sense; figure8: its first lobe's sense")
    laps: Positive = Field(1.0, description="circle and figure8: times around [-]")
    start_angle: Finite | None = Field(
        None, description="circle: polar angle of the reference's start (default: the point nearest the robot) [rad]"
    )
    points: list[tuple[Finite, Finite]] | None = Field(None, description="line, polyline, spline: the points [m]")
    error: Literal["radial", "reference"] = Field(
        "radial",
        description="the path error: radial, the distance to the path; reference, the distance to a "
        "point moving at uniform speed along it over the horizon",
    )
    tolerance: Positive | None = Field(
        None,
        description="path error at most this from join_time on (null: no "
        "constraint; join_time metrics then use 0.05 m) [m]",
    )
    join_time: NonNegative = Field(0.0, description="when the tolerance starts to hold [s]")
    sweep: bool = Field(
        True, description="circle: the polar angle swept about the centre must be laps x 2 pi in the path's direction"
    )

    @model_validator(mode="after")
    def _shape(self):
        if self.type == "circle" and (self.center is None or self.radius is None):
            raise ValueError("a circle needs center and radius")
        if self.type in ("line", "polyline") and (self.points is None or len(self.points) < 2):
            raise ValueError(f"a {self.type} needs at least two points")
        if self.type == "line" and len(self.points) != 2:
            raise ValueError("a line has exactly two points")
        if self.type == "figure8" and self.a is None:
            raise ValueError("a figure8 needs a (its half-width)")
        if self.type == "spline" and (self.points is None or len(self.points) < 4):
            raise ValueError("a spline needs at least four points")
        if self.points is not None and len(set(self.points)) < 2:  # zero length: no direction to follow
            raise ValueError(f"the points of a {self.type} all coincide: a path of zero length")
        if self.type == "csv" and self.csv is None:
            raise ValueError("a csv path needs csv (the file of x, y samples)")
        if self.laps != 1.0 and self.type not in ("circle", "figure8"):
            raise ValueError(f"laps applies to a circle or a figure8, not a {self.type}")
        return self


if TYPE_CHECKING:

    class ObjectiveCfg(Strict):
        def __getattr__(self, name: str) -> Any: ...
else:
    ObjectiveCfg = create_model(
        "ObjectiveCfg",
        __base__=Strict,
        __doc__="The objective: a weight per term (objective-term registry), and the terms' options.",
        **{
            t.name: (NonNegative, Field(0.0, description=f"weight of {t.name} [{t.unit}]: {t.description}"))
            for t in objectives.TERMS
        },
        **{
            name: (Literal[choices], Field(default, description=f"option of the {t.name} term: {t.description}"))
            for t in objectives.TERMS
            for name, choices, default in t.options
        },
    )


class AxisAngleCfg(Strict):
    axis: tuple[Finite, Finite, Finite] = Field(description="the rotation axis, world axes (any non-zero length)")
    angle: Finite | None = Field(None, description="the rotation angle [rad]")
    angle_deg: Finite | None = Field(None, description="the rotation angle [deg], instead of angle")


class AttitudeCfg(Strict):
    """The shell's attitude, rotating body vectors into world axes: exactly one of the three forms."""

    quaternion: tuple[Finite, Finite, Finite, Finite] | None = Field(
        None, description="a unit quaternion (w, x, y, z), Hamilton convention [-]"
    )
    matrix: (
        tuple[tuple[Finite, Finite, Finite], tuple[Finite, Finite, Finite], tuple[Finite, Finite, Finite]] | None
    ) = Field(None, description="a rotation matrix, by rows [-]")
    axis_angle: AxisAngleCfg | None = Field(None, description="a rotation about an axis")


class AttitudeSectionCfg(Strict):
    initial: AttitudeCfg | None = Field(None, description="the attitude at t = 0 (instead of phi, theta, psi)")
    terminal: AttitudeCfg | None = Field(
        None, description="the attitude required at T; its error is the geodesic angle [rad], either quaternion sign"
    )


class _ProblemFields(Strict):
    """A problem file. ``kind: simulate`` prescribes torques; ``kind: optimize`` asks a solver.
    ``solver`` names the solver used by default; each solver's own section (``integrator`` for
    simulate, else the solver's name) holds its options (:func:`problem_cfg_model`)."""

    kind: Literal["simulate", "optimize"] = Field(
        description="simulate: prescribed torques; optimize: a solver chooses them"
    )
    name: str | None = Field(None, description="the problem's name (default: the file's stem)")
    description: str = Field("", description="the task, in words")
    choices: list[str] = Field(
        [],
        description="the modelling choices the file makes where the paper is silent, "
        "one sentence each (copied into results)",
    )
    model: ModelCfg = Field(description="the robot model and its parameters")
    initial_state: InitialStateCfg = Field(
        InitialStateCfg(), description="the state at t = 0, by named quantities of the model"
    )
    output_dt: Positive = Field(0.02, description="output step of trajectories [s]")
    # simulate
    torques: dict[str, TorqueCfg] | None = Field(
        None,
        description="simulate: a torque profile per motor, by the model's torque names (tau1, tau2 on the "
        "full model), by type",
    )
    final_time: Duration | None = Field(None, description="simulate: the simulated time [s]")
    # optimize
    horizon: HorizonCfg | None = Field(None, description="optimize: the horizon, fixed or free")
    initial: dict[str, Finite] = Field(
        {},
        description="boundary conditions at t = 0 on report quantities of the "
        "model (e.g. tau1: 0) [each quantity's unit]",
    )
    terminal: dict[str, Finite] = Field(
        {},
        description="boundary conditions at T on report quantities of the model "
        "(e.g. x: 5, v: 1.5) [each quantity's unit]",
    )
    attitude: AttitudeSectionCfg | None = Field(
        None, description="the shell's attitude at t = 0 and at T (full 3-D model)"
    )
    steady_arrival: bool = Field(
        False, description="arrive rolling steadily with the motors idle: the model's steady quantities vanish at T"
    )
    bounds: BoundsCfg = Field(BoundsCfg(), description="torque, rate, angle, power and friction bounds")
    path: PathCfg | None = Field(None, description="a path to follow")
    objective: ObjectiveCfg = Field(ObjectiveCfg(), description="a weight per objective term, and the terms' options")
    paper: dict[str, Finite | str] = Field(
        {}, description="the paper's values for this experiment, for the results tables"
    )

    @model_validator(mode="after")
    def _kind(self):
        if self.kind == "simulate":
            if self.torques is None or self.final_time is None:
                raise ValueError("a simulate problem needs torques and final_time")
            shortest, key = self.final_time, "final_time"
        else:
            if self.horizon is None:
                raise ValueError("an optimize problem needs a horizon")
            if self.torques is not None:
                raise ValueError("an optimize problem chooses its own torques: remove 'torques'")
            h = self.horizon
            lo = h.T_min if h.T_min is not None or h.T_max is None else h.T_max / 10  # T_min's default
            shortest, key = (lo, "horizon.T_min") if h.free else (h.T, "horizon.T")
        if shortest is not None and shortest < self.output_dt:  # a trajectory needs two samples
            raise ValueError(
                f"{key} = {shortest:g} s is shorter than output_dt = {self.output_dt:g} s: "
                f"too short for the output grid"
            )
        return self


def problem_cfg_model() -> type[BaseModel]:
    """The problem-file model: :class:`_ProblemFields` plus, from the solver registry, the
    ``solver`` key and one typed section per solver (its ``Options``)."""
    from ..solvers import registry

    fields = {
        "solver": (
            Literal[registry.names()] | None,
            Field(
                None,
                description="the solver used when none is named (default: simulate for "
                "kind simulate, collocation for kind optimize)",
            ),
        )
    }
    for spec in registry.specs():
        # pydantic takes a Literal and a class alike as a field's type; mypy's inferred dict type does not
        fields[spec.section] = (  # type: ignore[assignment]
            spec.Options | None,
            Field(None, description=f"options of the {spec.name} solver"),
        )
    return create_model(  # type: ignore[call-overload]
        "ProblemCfg", __base__=_ProblemFields, __doc__=_ProblemFields.__doc__, **fields
    )


if TYPE_CHECKING:

    class ProblemCfg(_ProblemFields):
        solver: str | None

        def __getattr__(self, name: str) -> Any: ...  # a solver's section
else:
    ProblemCfg = problem_cfg_model()

"""The schema of a problem file: pydantic models of its sections, every float :data:`Finite`.

Unknown keys, wrong types and out-of-range values are validation errors; :mod:`sphere_opt.io.config`
turns them into one-line ConfigErrors. The initial-state keys come from the models
(:func:`initial_state_cfg`), the objective's weights from the objective registry, the solver
sections from the solver registry (:func:`problem_cfg_model`). ``python -m sphere_opt schema``
prints the JSON Schema.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, create_model, model_validator

from ..core import objectives
from ..models import MODELS, ModelEntry, StateField

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ModelCfg(Strict):
    name: Literal[tuple(MODELS)]  # the model registry is the one list of names
    params: dict[Literal["Ms", "Mp", "Is", "Rs", "l", "g"], Positive] = {}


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
                raise TypeError(f"state quantity {f.name!r}: {name} declares size {f.size} [{f.unit}], "
                                f"another model size {first.size} [{first.unit}]")
            uses.setdefault(f.description, []).append(name)
    fields = {}
    for key, (f, uses) in merged.items():
        kind = Finite if f.size == 1 else tuple[(Finite,) * f.size]
        text = "; ".join(f"{d} ({', '.join(names)})" for d, names in uses.items())
        fields[key] = (kind | None, Field(None, description=f"[{f.unit}] {text}"))
    return create_model("InitialStateCfg", __base__=Strict, __doc__=(
        "Initial state: the quantities of the chosen model (see each field). Everything missing "
        "defaults to rest with the pendulum down."), **fields)


InitialStateCfg = initial_state_cfg(MODELS)


class ConstantCfg(Strict):
    type: Literal["constant"]
    value: Finite


class SineCfg(Strict):
    type: Literal["sine"]
    amplitude: Finite
    omega: Finite
    phase: Finite = 0.0
    offset: Finite = 0.0


class ThreePieceCfg(Strict):
    type: Literal["three_piece"]
    M0: Finite
    t1: Positive
    M1: Finite
    t2: Positive
    M2: Finite
    Mf: Finite


class CubicSplineCfg(Strict):
    type: Literal["cubic_spline"]
    values: list[Finite] = Field(min_length=2)


class SamplesCfg(Strict):
    type: Literal["samples"]
    times: list[Finite] | None = None
    values: list[Finite] | None = None
    csv: str | None = None
    hold: Literal["linear", "previous"] = "linear"

    @model_validator(mode="after")
    def _one_source(self):
        if (self.csv is None) == (self.times is None or self.values is None):
            raise ValueError("give either csv, or both times and values")
        if self.times is not None and len(self.times) != len(self.values):
            raise ValueError("times and values must have the same length")
        return self


TorqueCfg = Annotated[ConstantCfg | SineCfg | ThreePieceCfg | CubicSplineCfg | SamplesCfg, Field(discriminator="type")]


class HorizonCfg(Strict):
    T: Positive | None = None
    free: bool = False
    T_min: Positive | None = None
    T_max: Positive | None = None
    guess: Positive | None = None

    @model_validator(mode="after")
    def _check(self):
        if not self.free:
            if self.T is None:
                raise ValueError("a fixed horizon needs T")
        else:
            if self.T_min is None or self.T_max is None or not self.T_min < self.T_max:
                raise ValueError("a free horizon needs T_min < T_max")
        return self


class BoundsCfg(Strict):
    tau: tuple[Finite, Finite] = (-6.0, 6.0)
    tau_rate: Positive | None = None
    angles: dict[Literal["alpha", "lam", "xi"], tuple[Finite, Finite]] = {}
    power: Positive | None = None
    power_sum: Positive | None = None
    friction: Positive | None = None  # ground friction coefficient mu: |F_t| <= mu N throughout

    @model_validator(mode="after")
    def _order(self):
        if not self.tau[0] < self.tau[1]:
            raise ValueError(f"tau bounds must satisfy lo < hi, got {list(self.tau)}")
        for k, (lo, hi) in self.angles.items():
            if not lo < hi:
                raise ValueError(f"angle bounds for {k} must satisfy lo < hi")
        return self


class PathCfg(Strict):
    """A path. circle: center, radius [m]. line/polyline: points [m]. figure8: the lemniscate of
    Bernoulli with half-width a [m] (it spans 2a by a / sqrt 2), crossing point center [m] (default: the
    robot's start), turned by rotation [rad]; direction is its first lobe's sense. spline: a C2
    cubic spline through points (at least 4). csv: points read from the file csv (columns x, y
    [m], relative to the problem file), joined by straight segments, or by a spline with smooth.
    laps: circle and figure8 only."""

    type: Literal["circle", "line", "polyline", "figure8", "spline", "csv"]
    center: tuple[Finite, Finite] | None = None
    radius: Positive | None = None
    a: Positive | None = None
    rotation: Finite = 0.0
    csv: str | None = None
    smooth: bool = False
    direction: Literal["ccw", "cw"] = "ccw"
    laps: Positive = 1.0
    start_angle: Finite | None = None
    points: list[tuple[Finite, Finite]] | None = None
    error: Literal["radial", "reference"] = "radial"
    tolerance: Positive | None = None
    join_time: NonNegative = 0.0
    sweep: bool = True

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
        if self.type == "csv" and self.csv is None:
            raise ValueError("a csv path needs csv (the file of x, y samples)")
        if self.laps != 1.0 and self.type not in ("circle", "figure8"):
            raise ValueError(f"laps applies to a circle or a figure8, not a {self.type}")
        return self


ObjectiveCfg = create_model(
    "ObjectiveCfg", __base__=Strict, __doc__="The objective: a weight per term (objective-term registry), and the "
                                             "terms' options.",
    **{t.name: (NonNegative, Field(0.0, description=f"weight of {t.name} [{t.unit}]: {t.description}"))
       for t in objectives.TERMS},
    **{name: (Literal[choices], default) for name, choices, default in objectives.options()})


class _ProblemFields(Strict):
    """A problem file. ``kind: simulate`` prescribes torques; ``kind: optimize`` asks a solver.
    ``solver`` names the solver used by default; each solver's own section (``integrator`` for
    simulate, else the solver's name) holds its options (:func:`problem_cfg_model`)."""

    kind: Literal["simulate", "optimize"]
    name: str | None = None
    description: str = ""
    choices: list[str] = []
    model: ModelCfg
    initial_state: InitialStateCfg = InitialStateCfg()
    output_dt: Positive = 0.02
    # simulate
    torques: dict[Literal["tau1", "tau2"], TorqueCfg] | None = None
    final_time: Positive | None = None
    # optimize
    horizon: HorizonCfg | None = None
    initial: dict[str, Finite] = {}
    terminal: dict[str, Finite] = {}
    steady_arrival: bool = False
    bounds: BoundsCfg = BoundsCfg()
    path: PathCfg | None = None
    objective: ObjectiveCfg = ObjectiveCfg()
    paper: dict[str, Finite | str] = {}

    @model_validator(mode="after")
    def _kind(self):
        if self.kind == "simulate":
            if self.torques is None or self.final_time is None:
                raise ValueError("a simulate problem needs torques and final_time")
        else:
            if self.horizon is None:
                raise ValueError("an optimize problem needs a horizon")
            if self.torques is not None:
                raise ValueError("an optimize problem chooses its own torques: remove 'torques'")
        return self


def problem_cfg_model() -> type[BaseModel]:
    """The problem-file model: :class:`_ProblemFields` plus, from the solver registry, the
    ``solver`` key and one typed section per solver (its ``Options``)."""
    from ..solvers import registry

    fields = {"solver": (Literal[registry.names()] | None,
                         Field(None, description="the solver used when none is named (default: simulate for "
                                                 "kind simulate, collocation for kind optimize)"))}
    for spec in registry.specs():
        fields[spec.section] = (spec.Options | None, Field(None, description=f"options of the {spec.name} solver"))
    return create_model("ProblemCfg", __base__=_ProblemFields, __doc__=_ProblemFields.__doc__, **fields)


ProblemCfg = problem_cfg_model()

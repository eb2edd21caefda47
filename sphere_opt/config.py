"""Problem files: pydantic schemas for the YAML, safe loading, and conversion to a Problem.

Unknown keys, wrong types and out-of-range values are errors (:class:`ConfigError`, one line).
YAML is read with PyYAML's safe loader only (a subclass that also refuses duplicate keys), and
the document is checked before validation (:mod:`sphere_opt.document`: text, nesting depth,
size after aliases, no non-finite number anywhere); every float of the schema is
:data:`Finite`. ``python -m sphere_opt schema`` prints the JSON Schema.
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model, model_validator

from . import objectives
from .document import read_document
from .models import MODELS, ModelEntry, StateField, build_model
from .overrides import OverrideError, apply_overrides
from .params import RobotParams
from .paths import Circle, Lemniscate, Polyline, Spline, read_points_csv
from .problem import Bounds, Horizon, Objective, PathSpec, Problem
from .torques import Constant, ControlLaw, CubicSpline, Samples, Sine, ThreePieceSpline

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]


class ConfigError(ValueError):
    """A problem file is invalid; the message is one line."""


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
    from .solvers import registry

    fields = {"solver": (Literal[registry.names()] | None,
                         Field(None, description="the solver used when none is named (default: simulate for "
                                                 "kind simulate, collocation for kind optimize)"))}
    for spec in registry.specs():
        fields[spec.section] = (spec.Options | None, Field(None, description=f"options of the {spec.name} solver"))
    return create_model("ProblemCfg", __base__=_ProblemFields, __doc__=_ProblemFields.__doc__, **fields)


ProblemCfg = problem_cfg_model()


def _format(exc: ValidationError) -> str:
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err["loc"] if not str(p).startswith("function-"))
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        msg = "unknown key"
    more = f" (and {len(exc.errors()) - 1} more)" if len(exc.errors()) > 1 else ""
    return f"{loc}: {msg}{more}" if loc else f"{msg}{more}"


def load_config(path: str | Path, overrides=()) -> ProblemCfg:
    """Read and validate a YAML problem file (safe loader only). ``overrides``: ``KEY.PATH=VALUE``
    strings (the command line's ``--set``) applied to the file's data before validation, the
    value read as YAML (:func:`apply_overrides`)."""
    path = Path(path)
    data = resolve_extends(read_mapping(path), path)
    data.setdefault("name", path.stem)
    try:
        data = apply_overrides(data, overrides)
    except OverrideError as exc:
        raise ConfigError(str(exc)) from None
    try:
        cfg = ProblemCfg.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"{path}: {_format(exc)}") from None
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply") from None
    return cfg


def read_mapping(path: Path) -> dict:
    """A problem file's YAML mapping, read by :func:`sphere_opt.document.read_document` (safe
    loader, duplicate keys, depth, aliases, non-finite numbers); one-line ConfigErrors."""
    data = read_document(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a problem file must be a mapping")
    return data


def deep_merge(base: dict, changes: dict) -> dict:
    """``base`` with ``changes`` applied: mappings merge key by key (recursively), any other
    value (scalar, list) replaces the base's."""
    out = dict(base)
    for k, v in changes.items():
        out[k] = deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def resolve_extends(data: dict, path: str | Path, _seen: tuple = ()) -> dict:
    """A problem file's mapping with its ``extends: <base.yaml>`` resolved (path relative to the
    file): the base (itself resolved) deep-merged with this file's keys (:func:`deep_merge`).
    The base's ``name`` is not inherited; ``choices`` and other lists replace the base's, so a
    variant's choices say what differs. A missing base or a cycle is a one-line ConfigError."""
    if "extends" not in data:
        return data
    path = Path(path).resolve()
    ref = data["extends"]
    if not isinstance(ref, str):
        raise ConfigError(f"{path}: extends: must be a file name, got {ref!r}")
    base_path = (path.parent / ref).resolve()
    if base_path in (*_seen, path):
        chain = " -> ".join(p.name for p in (*_seen, path, base_path))
        raise ConfigError(f"{path}: extends: cycle {chain}")
    try:
        base_data = read_mapping(base_path)
    except ConfigError as exc:
        raise ConfigError(f"{path}: extends: {exc}") from None
    base = {k: v for k, v in resolve_extends(base_data, base_path, (*_seen, path)).items() if k != "name"}
    return deep_merge(base, {k: v for k, v in data.items() if k != "extends"})


def problem_data(path: str | Path) -> dict:
    """A problem file's mapping with ``extends`` resolved, before validation (for tools that
    vary a problem, or list what a variant changes)."""
    return resolve_extends(read_mapping(Path(path)), path)


def variant_base(path: str | Path) -> Path | None:
    """The base file a problem file ``extends`` (resolved path), or None: the one test of
    whether a file is a variant of another (the ``*_paper`` files are)."""
    data = read_mapping(Path(path))
    ref = data.get("extends")
    return (Path(path).resolve().parent / ref).resolve() if isinstance(ref, str) else None


def _profile(spec, base_dir: Path) -> tuple:
    if isinstance(spec, ConstantCfg):
        return Constant(), [spec.value]
    if isinstance(spec, SineCfg):
        return Sine(), [spec.amplitude, spec.omega, spec.phase, spec.offset]
    if isinstance(spec, ThreePieceCfg):
        return ThreePieceSpline(), [spec.M0, spec.t1, spec.M1, spec.t2, spec.M2, spec.Mf]
    if isinstance(spec, CubicSplineCfg):
        return CubicSpline(len(spec.values)), list(spec.values)
    if spec.csv is not None:
        times, values = Samples.read_csv(base_dir / spec.csv)
    else:
        times, values = spec.times, spec.values
    return Samples(times, spec.hold), list(values)


def _checked_profile(spec, base_dir: Path, T: float, where: str) -> tuple:
    """:func:`_profile`, with the rules that need the horizon T, as a ConfigError naming ``where``."""
    try:
        if isinstance(spec, ThreePieceCfg):
            ThreePieceSpline.check_knots(spec.t1, spec.t2, T)
        return _profile(spec, base_dir)
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _path(cfg: PathCfg, x0_xy: tuple[float, float], base_dir: Path = Path(".")) -> PathSpec:
    sense = 1 if cfg.direction == "ccw" else -1
    if cfg.type == "figure8":
        center = tuple(cfg.center) if cfg.center is not None else x0_xy
        return PathSpec(Lemniscate(center, cfg.a, sense, cfg.rotation, cfg.laps), cfg.error, cfg.tolerance,
                        cfg.join_time, cfg.sweep)
    if cfg.type in ("spline", "csv"):
        try:
            pts = tuple(tuple(p) for p in cfg.points) if cfg.type == "spline" else read_points_csv(base_dir / cfg.csv)
            path = Spline(pts) if cfg.type == "spline" or cfg.smooth else Polyline(pts)
        except ValueError as exc:
            raise ConfigError(f"path: {exc}") from None
        return PathSpec(path, cfg.error, cfg.tolerance, cfg.join_time, cfg.sweep)
    if cfg.type == "circle":
        start = cfg.start_angle
        if start is None:  # the reference starts at the point of the circle nearest the robot
            start = float(np.arctan2(x0_xy[1] - cfg.center[1], x0_xy[0] - cfg.center[0]))
        path = Circle(tuple(cfg.center), cfg.radius, 1 if cfg.direction == "ccw" else -1, start, cfg.laps)
    else:
        path = Polyline(tuple(tuple(p) for p in cfg.points))
    return PathSpec(path, cfg.error, cfg.tolerance, cfg.join_time, cfg.sweep)


def _ground_position(model, x0: np.ndarray) -> tuple[float, float]:
    """The shell centre's ground position (x, y) [m] in the state x0 (y = 0 on a line)."""
    rep = model.evaluate_report(np.asarray(x0, dtype=float)[:, None], np.zeros((model.nu, 1)))
    return float(rep["x"][0]), float(rep["y"][0])


def build_problem(cfg: ProblemCfg, base_dir: str | Path = ".") -> Problem:
    """Turn a validated config into a :class:`Problem` (raises ConfigError on bad values)."""
    params = RobotParams().with_overrides(**cfg.model.params)
    model = build_model(cfg.model.name, params)
    try:
        x0 = model.state_from(cfg.initial_state.model_dump(exclude_none=True))
    except ValueError as exc:
        raise ConfigError(f"initial_state: {exc}") from None
    valid = set(model.report_names)
    for sect in ("initial", "terminal"):
        bad = sorted(set(getattr(cfg, sect)) - valid)
        if bad:
            raise ConfigError(f"{sect}: unknown quantity {bad[0]!r} for model {model.name}; "
                              f"choose from {sorted(valid)}")
    for name in cfg.bounds.angles:
        if name not in valid:
            raise ConfigError(f"bounds.angles: {name!r} does not exist in model {model.name}")
    law, law_params = None, None
    if cfg.kind == "simulate":
        names = tuple(m.torque for m in model.motors)
        extra = sorted(set(cfg.torques) - set(names))
        missing = [n for n in names if n not in cfg.torques]
        if extra or missing:
            raise ConfigError(f"torques: model {model.name} needs exactly {list(names)}")
        profs = [_checked_profile(cfg.torques[n], Path(base_dir), cfg.final_time, f"torques.{n}") for n in names]
        law = ControlLaw(tuple(p for p, _ in profs))
        law_params = np.concatenate([np.asarray(v, dtype=float) for _, v in profs])
        horizon = Horizon(cfg.final_time)
    else:
        h = cfg.horizon
        if h.free:
            horizon = Horizon(h.guess or 0.5 * (h.T_min + h.T_max), True, h.T_min, h.T_max)
        else:
            horizon = Horizon(h.T)
    if cfg.path is not None and len(model.ground) == 1 and cfg.path.type not in ("line", "polyline"):
        raise ConfigError(f"path: {model.name} rolls along a line (a planar model cannot follow a {cfg.path.type})")
    b = cfg.bounds
    return Problem(
        name=cfg.name or "problem",
        model=model,
        x0=x0,
        horizon=horizon,
        initial=dict(cfg.initial),
        terminal=dict(cfg.terminal),
        steady_arrival=cfg.steady_arrival,
        bounds=Bounds(tuple(b.tau), b.tau_rate, {k: tuple(v) for k, v in b.angles.items()}, b.power, b.power_sum,
                      b.friction),
        path=None if cfg.path is None else _path(cfg.path, _ground_position(model, x0), Path(base_dir)),
        objective=Objective(**cfg.objective.model_dump()),
        law=law,
        law_params=law_params,
        choices=tuple(cfg.choices),
        **solver_settings(cfg, base_dir),
    )


def solver_settings(cfg: ProblemCfg, base_dir: str | Path = ".") -> dict:
    """The Problem fields a file's solver settings fill: ``solver``, ``solver_options`` (every
    registered solver's Options, from its section or its defaults) and ``source``."""
    from .solvers import registry

    return {"solver": cfg.solver,
            "solver_options": {spec.name: section_options(cfg, spec) for spec in registry.specs()},
            "source": {"config": cfg.model_dump(mode="json", exclude_unset=True),
                       "base_dir": str(Path(base_dir).resolve())}}


def section_options(cfg: ProblemCfg, spec):
    """The Options of solver ``spec`` (a registry entry) from the file: its section over what the
    solver's ``defaults_from(cfg)`` inherits, with the file's ``output_dt`` passed on unless the
    section sets its own."""
    section = getattr(cfg, spec.section)
    data = {} if section is None else section.model_dump(exclude_unset=True)
    inherited = getattr(spec.module, "defaults_from", None)  # e.g. shooting: the ga section's family
    if inherited is not None:
        data = {**inherited(cfg), **data}
    if "output_dt" in spec.Options.model_fields:
        data.setdefault("output_dt", cfg.output_dt)
    return spec.Options.model_validate(data)


def solver_options(cfg: ProblemCfg, solver: str | None = None):
    """(solver name, validated Options) for a config: the solver named, else the file's
    ``solver``, else ``simulate``/``collocation`` by kind (:func:`section_options`)."""
    from .solvers import registry

    name = solver or cfg.solver or ("simulate" if cfg.kind == "simulate" else "collocation")
    if (name == "simulate") != (cfg.kind == "simulate"):
        raise ConfigError(f"solver {name!r} does not apply to a problem of kind {cfg.kind!r}")
    try:
        spec = registry.get(name)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    return name, section_options(cfg, spec)


def load_problem(path: str | Path, overrides=()) -> tuple[Problem, ProblemCfg]:
    """Load, validate and build a problem file; returns (problem, config). The problem carries
    the file's solver settings (``problem.solver``, ``problem.solver_options``), which
    :func:`sphere_opt.solve` uses; ``overrides`` as in :func:`load_config`."""
    cfg = load_config(path, overrides)
    return build_problem(cfg, Path(path).parent), cfg


def json_schema() -> dict:
    """JSON Schema of problem files."""
    return ProblemCfg.model_json_schema()


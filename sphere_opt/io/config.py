"""Problem files: safe loading, ``extends:``, and conversion to a Problem and solver options.

Every error is a :class:`ConfigError` with a one-line message. YAML is read with PyYAML's safe
loader only (a subclass that also refuses duplicate keys), and the document is checked before
validation (:mod:`sphere_opt.io.document`: text, nesting depth, size after aliases, no non-finite
number anywhere); the schema it is validated against is :mod:`sphere_opt.io.schema`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from ..core.errors import ConfigError
from ..core.params import RobotParams
from ..core.paths import Circle, Lemniscate, Polyline, Spline, read_points_csv
from ..core.problem import Bounds, Horizon, Objective, PathSpec, Problem
from ..core.torques import Constant, ControlLaw, CubicSpline, Samples, Sine, ThreePieceSpline
from ..models import build_model
from .document import check_document, read_document
from .files import check_csv
from .overrides import OverrideError, apply_overrides
from .schema import ConstantCfg, CubicSplineCfg, PathCfg, ProblemCfg, SineCfg, ThreePieceCfg


def _number(value) -> str:
    """A non-finite input as the document check writes it (``inf``, ``nan``), whatever its spelling."""
    try:
        return str(float(value))
    except (TypeError, ValueError):
        return repr(value)


def _format(exc: ValidationError) -> str:
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err["loc"] if not str(p).startswith("function-"))
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        msg = "unknown key"
    elif err["type"] == "finite_number":  # as the document check says it of .inf and .nan
        msg = f"must be a finite number, got {_number(err['input'])}"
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
    if overrides:  # a --set value gets the file's document check (non-finite numbers, depth, size)
        check_document(data, f"{path} with --set")
    try:
        cfg = ProblemCfg.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"{path}: {_format(exc)}") from None
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply") from None
    return cfg


def read_mapping(path: Path) -> dict:
    """A problem file's YAML mapping, read by :func:`sphere_opt.io.document.read_document` (safe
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
        times, values = Samples.read_csv(check_csv(base_dir / spec.csv))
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
    # The keys each path type needs are there: PathCfg's validator checked them (the asserts say so to mypy).
    sense = 1 if cfg.direction == "ccw" else -1
    path: Circle | Polyline | Spline
    if cfg.type == "figure8":
        assert cfg.a is not None
        center = cfg.center if cfg.center is not None else x0_xy
        return PathSpec(
            Lemniscate(center, cfg.a, sense, cfg.rotation, cfg.laps), cfg.error, cfg.tolerance, cfg.join_time, cfg.sweep
        )
    if cfg.type in ("spline", "csv"):
        try:
            if cfg.type == "spline":
                assert cfg.points is not None
                pts = tuple(cfg.points)
            else:
                assert cfg.csv is not None
                pts = read_points_csv(check_csv(base_dir / cfg.csv))
                if len(set(pts)) < 2:
                    raise ValueError(f"{base_dir / cfg.csv}: the points all coincide: a path of zero length")
            path = Spline(pts) if cfg.type == "spline" or cfg.smooth else Polyline(pts)
        except ValueError as exc:
            raise ConfigError(f"path: {exc}") from None
        return PathSpec(path, cfg.error, cfg.tolerance, cfg.join_time, cfg.sweep)
    if cfg.type == "circle":
        assert cfg.center is not None and cfg.radius is not None
        start = cfg.start_angle
        if start is None:  # the reference starts at the point of the circle nearest the robot
            start = float(np.arctan2(x0_xy[1] - cfg.center[1], x0_xy[0] - cfg.center[0]))
        path = Circle(cfg.center, cfg.radius, 1 if cfg.direction == "ccw" else -1, start, cfg.laps)
    else:
        assert cfg.points is not None
        path = Polyline(tuple(cfg.points))
    return PathSpec(path, cfg.error, cfg.tolerance, cfg.join_time, cfg.sweep)


def _ground_position(model, x0: np.ndarray) -> tuple[float, float]:
    """The shell centre's ground position (x, y) [m] in the state x0 (y = 0 on a line)."""
    rep = model.evaluate_report(np.asarray(x0, dtype=float)[:, None], np.zeros((model.nu, 1)))
    return float(rep["x"][0]), float(rep["y"][0])


def _attitude(cfg: Any) -> dict | None:
    """An attitude section as the mapping :func:`sphere_opt.core.attitude.quaternion` reads, or None."""
    return None if cfg is None else cfg.model_dump(exclude_none=True)


def build_problem(cfg: ProblemCfg, base_dir: str | Path = ".") -> Problem:
    """Turn a validated config into a :class:`Problem` (raises ConfigError on bad values)."""
    params = RobotParams().with_overrides(**cfg.model.params)
    model = build_model(cfg.model.name, params)
    try:
        x0 = model.state_from(cfg.initial_state.model_dump(exclude_none=True))
    except ValueError as exc:
        raise ConfigError(f"initial_state: {exc}") from None
    # unknown initial / terminal quantities and angle names: Problem's own check (core.problem), the one path
    law, law_params = None, None
    if cfg.kind == "simulate":
        assert cfg.torques is not None and cfg.final_time is not None  # checked by the schema (as the horizon)
        names = tuple(m.torque for m in model.motors)
        extra = sorted(set(cfg.torques) - set(names))
        missing = [n for n in names if n not in cfg.torques]
        if extra or missing:
            raise ConfigError(f"torques: model {model.name} needs exactly {list(names)}")
        torques: dict[str, Any] = {k: v for k, v in cfg.torques.items()}  # keyed by str, as the motors' names
        profs = [_checked_profile(torques[n], Path(base_dir), cfg.final_time, f"torques.{n}") for n in names]
        law = ControlLaw(tuple(p for p, _ in profs))
        law_params = np.concatenate([np.asarray(v, dtype=float) for _, v in profs])
        horizon = Horizon(cfg.final_time)
    else:
        h = cfg.horizon
        assert h is not None
        if h.free:
            assert h.T_max is not None
            T_min = h.T_min if h.T_min is not None else h.T_max / 10  # the schema's default
            T0 = h.guess
            if T0 is None:  # from the distance and the model's speed (Model.travel_time), inside the bounds
                spec = None if cfg.path is None else _path(cfg.path, _ground_position(model, x0), Path(base_dir))
                est = model.travel_time(x0, dict(cfg.terminal), spec, max(abs(v) for v in cfg.bounds.tau))
                T0 = float(min(max(est, T_min), h.T_max)) if est > 0 else 0.5 * (T_min + h.T_max)
            horizon = Horizon(T0, True, T_min, h.T_max)
        else:
            assert h.T is not None
            horizon = Horizon(h.T)
    if cfg.path is not None and len(model.ground) == 1 and cfg.path.type not in ("line", "polyline"):
        raise ConfigError(f"path: {model.name} rolls along a line (a planar model cannot follow a {cfg.path.type})")
    b = cfg.bounds
    att = cfg.attitude
    if (
        att is not None
        and att.initial is not None
        and {"phi", "theta", "psi"} & set(cfg.initial_state.model_fields_set)
    ):
        raise ConfigError("attitude.initial: give the initial attitude once, here or as initial_state.phi/theta/psi")
    return Problem(
        name=cfg.name or "problem",
        model=model,
        x0=x0,
        horizon=horizon,
        initial=dict(cfg.initial),
        terminal=dict(cfg.terminal),
        steady_arrival=cfg.steady_arrival,
        bounds=Bounds(b.tau, b.tau_rate, {k: v for k, v in b.angles.items()}, b.power, b.power_sum, b.friction),
        path=None if cfg.path is None else _path(cfg.path, _ground_position(model, x0), Path(base_dir)),
        objective=Objective(**cfg.objective.model_dump()),
        law=law,
        law_params=law_params,
        choices=tuple(cfg.choices),
        initial_attitude=_attitude(att.initial if att else None),
        terminal_attitude=_attitude(att.terminal if att else None),
        **solver_settings(cfg, base_dir),
    )


def solver_settings(cfg: ProblemCfg, base_dir: str | Path = ".") -> dict:
    """The Problem fields a file's solver settings fill: ``solver``, ``solver_options`` (every
    registered solver's Options, from its section or its defaults) and ``source``."""
    from ..solvers import registry

    return {
        "solver": cfg.solver,
        "solver_options": {spec.name: section_options(cfg, spec) for spec in registry.specs()},
        "source": {
            "config": cfg.model_dump(mode="json", exclude_unset=True),
            "base_dir": str(Path(base_dir).resolve()),
        },
    }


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
    ``solver``, else the registry's default for its kind (:func:`section_options`)."""
    from ..solvers import registry

    name = solver or cfg.solver or registry.default_name(cfg.kind)
    if (name == registry.default_name("simulate")) != (cfg.kind == "simulate"):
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

"""Per-point CasADi Functions of both NLPs (collocation and shooting): what is constrained or
integrated at a point.

Each is a small SX Function, evaluated at many points at once through ``Function.map``, so the
NLP graph (and its derivatives) is built from a handful of small pieces.
"""

from __future__ import annotations

import casadi as ca

from ..core.paths import Circle
from ..core.problem import PathSpec
from ..models.base import Model


def signed_error(spec: PathSpec | None) -> bool:
    """True when the path error has a smooth signed form (radial error to a circle): then
    |e| <= c is written as -c <= e <= c; otherwise as e^2 <= c^2."""
    return spec is not None and spec.error == "radial" and isinstance(spec.path, Circle)


def path_error_sx(spec: PathSpec, x, y, t, T):
    """(e^2, e_signed) of the path error at (x, y) and time t; e_signed is 0 unless
    :func:`signed_error`. Uses the path's own definitions (``paths``), as the metrics do."""
    if spec.error == "reference":
        xr, yr = spec.path.reference(t, T)
        return (x - xr) ** 2 + (y - yr) ** 2, ca.SX(0)
    if isinstance(spec.path, Circle):
        e = spec.path.signed_radial(x, y)
        return e**2, e
    # polyline: piecewise smooth (fmin over segments), squared without a root (smooth on the path)
    return spec.path.squared_distance(x, y), ca.SX(0)


def point_function(model: Model, spec: PathSpec | None, angle_names: tuple[str, ...]) -> ca.Function:
    """``(x, u, t, T) -> (power[nu], angles[na], xy[2], err2, errs)`` at one point."""
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    t, T = ca.SX.sym("t"), ca.SX.sym("T")
    rep = model.report(x=x, u=u)
    power = model.power(x, u)
    angles = ca.vertcat(*[rep[n] for n in angle_names]) if angle_names else ca.SX(0, 1)
    xy = ca.vertcat(rep["x"], rep["y"])
    err2, errs = (ca.SX(0), ca.SX(0)) if spec is None else path_error_sx(spec, rep["x"], rep["y"], t, T)
    return ca.Function(
        "point",
        [x, u, t, T],
        [power, angles, xy, err2, errs],
        ["x", "u", "t", "T"],
        ["power", "angles", "xy", "err2", "errs"],
    )


def report_function(model: Model, names: tuple[str, ...]) -> ca.Function:
    """``(x, u) -> (vals[len(names)])``: report quantities, for boundary conditions."""
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    rep = model.report(x=x, u=u)
    vals = ca.vertcat(*[rep[n] for n in names]) if names else ca.SX(0, 1)
    return ca.Function("report_bc", [x, u], [vals], ["x", "u"], ["vals"])


def depends_on_control(model: Model, name: str) -> bool:
    """Whether report quantity ``name`` depends on the torques (else only on the state)."""
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    return bool(ca.depends_on(model.report(x=x, u=u)[name], u))


def sweep_function(spec: PathSpec, n: int) -> ca.Function:
    """``(xy[2, n]) -> swept`` polar angle [rad], signed by the circle's direction, as the sum
    of atan2 increments between consecutive points (``Circle.swept_angle``): smooth, no jump."""
    xy = ca.SX.sym("xy", 2, n)
    assert isinstance(spec.path, Circle)  # a sweep is about a circle's centre
    return ca.Function("sweep", [xy], [spec.path.swept_angle(xy[0, :].T, xy[1, :].T)], ["xy"], ["swept"])

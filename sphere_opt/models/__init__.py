"""Robot models: each a :class:`Model` of named CasADi Functions and the physics callers need.

Adding a model: one file here with a :class:`Model` subclass and its factory, and one line in
:data:`MODELS`.
"""
from __future__ import annotations

from collections.abc import Callable

from ..params import RobotParams
from .base import Model, Motor, PlotGroup
from .full_3d import full_3d
from .planar import planar_exact, planar_small_angle

MODELS: dict[str, Callable[[RobotParams | None], Model]] = {
    "full_3d": full_3d,
    "planar_exact": planar_exact,
    "planar_small_angle": planar_small_angle,
}


def build_model(name: str, params: RobotParams | None = None) -> Model:
    """Build a model by name (one of :data:`MODELS`)."""
    try:
        factory = MODELS[name]
    except KeyError:
        raise ValueError(f"unknown model {name!r}; choose one of {sorted(MODELS)}") from None
    return factory(params)


__all__ = ["MODELS", "Model", "Motor", "PlotGroup", "build_model", "full_3d", "planar_exact", "planar_small_angle"]

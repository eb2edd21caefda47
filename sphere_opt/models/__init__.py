"""Robot models: each a :class:`Model` of named CasADi Functions and the physics callers need.

Adding a model: one file here with a :class:`Model` subclass (with its
:attr:`~Model.state_fields`) and its factory, and one line in :data:`MODELS`.
"""

from __future__ import annotations

from ..core.params import RobotParams
from .base import Model, ModelEntry, Motor, PlotGroup, StateField
from .full_3d import Full3DModel, full_3d
from .planar import PlanarModel, planar_exact, planar_small_angle

MODELS: dict[str, ModelEntry] = {
    "full_3d": ModelEntry(Full3DModel, full_3d),
    "planar_exact": ModelEntry(PlanarModel, planar_exact),
    "planar_small_angle": ModelEntry(PlanarModel, planar_small_angle),
}


def build_model(name: str, params: RobotParams | None = None) -> Model:
    """Build a model by name (one of :data:`MODELS`)."""
    try:
        entry = MODELS[name]
    except KeyError:
        raise ValueError(f"unknown model {name!r}; choose one of {sorted(MODELS)}") from None
    return entry.build(params)


__all__ = [
    "MODELS",
    "Model",
    "ModelEntry",
    "Motor",
    "PlotGroup",
    "StateField",
    "build_model",
    "full_3d",
    "planar_exact",
    "planar_small_angle",
]

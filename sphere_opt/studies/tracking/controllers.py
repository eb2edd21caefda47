"""The controllers by name: ``open_loop`` (the plan's torques alone, the baseline), ``tvlqr``
(:mod:`.tvlqr`) and ``nmpc`` (:mod:`.nmpc`). Each has ``step(k, x) -> du`` (2,) [N m]: the
correction to the plan's torque over control period k from the measured state x (13,)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.errors import ConfigError
from ...models import build_model
from .plan import Plan


@dataclass
class OpenLoop:
    """No feedback: du = 0."""

    name: str = "open_loop"

    def step(self, k: int, x: np.ndarray) -> np.ndarray:
        return np.zeros(2)


CONTROLLERS = ("open_loop", "tvlqr", "nmpc")


def make_controller(name: str, plan: Plan, dt: float, options: dict | None = None):
    """The controller ``name`` for ``plan`` at control period ``dt`` [s], built on the full model
    with the plan's (nominal) parameters: the controller does not know the mismatch."""
    if name == "open_loop":
        return OpenLoop()
    model = build_model("full_3d", plan.params)
    if name == "tvlqr":
        from .tvlqr import TVLQR

        return TVLQR.build(model, plan, dt)
    if name == "nmpc":
        from .nmpc import NMPC, NMPCOptions

        return NMPC.build(model, plan, dt, NMPCOptions(**(options or {})))
    raise ConfigError(f"--controller: unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")

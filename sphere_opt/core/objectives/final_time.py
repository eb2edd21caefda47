"""final_time [s]: the horizon T."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .base import ObjectiveTerm

if TYPE_CHECKING:
    from ..motion import Motion
    from ..problem import Objective


class FinalTime(ObjectiveTerm):
    def metric(self, motion: Motion, objective: Objective) -> np.ndarray:
        return np.asarray(motion.t[..., -1], dtype=float)

    def form(self, objective: Objective) -> str:
        return "time"


TERM = FinalTime("final_time", "s", "the final time T")

"""final_time [s]: the horizon T."""
from __future__ import annotations

import numpy as np

from .base import ObjectiveTerm


class FinalTime(ObjectiveTerm):
    def metric(self, motion, objective):
        return np.asarray(motion.t[..., -1], dtype=float)

    def form(self, objective) -> str:
        return "time"


TERM = FinalTime("final_time", "s", "the final time T")

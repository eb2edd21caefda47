"""Seeds of repeated runs: derived from the user's seed with numpy's SeedSequence, so that runs
of different seeds never share a stream (``seed + run`` made seed 1's second run seed 2's first)."""

from __future__ import annotations

import numpy as np


def run_seeds(seed: int, n_runs: int) -> list[int]:
    """``n_runs`` 32-bit seeds for the runs of seed ``seed``: the first word of each child of
    ``SeedSequence(seed).spawn(n_runs)``; the same seed always gives the same list."""
    return [int(child.generate_state(1)[0]) for child in np.random.SeedSequence(seed).spawn(n_runs)]

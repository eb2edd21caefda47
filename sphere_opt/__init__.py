"""sphere_opt: dynamics and trajectory optimisation of a pendulum-driven spherical robot."""
from __future__ import annotations

__version__ = "0.1.0"

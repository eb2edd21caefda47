"""Physical parameters of the pendulum-driven spherical robot (paper Table 1)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace


@dataclass(frozen=True)
class RobotParams:
    """Robot parameters in SI units; defaults are Naderi & Azizi, Table 1.

    Attributes:
        Ms: shell mass [kg].
        Mp: pendulum point mass [kg].
        Is: shell moment of inertia, isotropic, about its centre [kg m^2].
        Rs: shell radius [m].
        l: pendulum arm, shell centre to the point mass [m].
        g: gravitational acceleration [m/s^2].
    """

    Ms: float = 10.0
    Mp: float = 6.0
    Is: float = 1.0
    Rs: float = 0.5
    l: float = 0.4
    g: float = 9.81

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not v > 0:
                raise ValueError(f"RobotParams.{f.name} must be a positive number, got {v!r}")
        if self.l >= self.Rs:
            raise ValueError(
                f"RobotParams.l ({self.l}) must be smaller than Rs ({self.Rs}): the pendulum sits inside the shell"
            )

    def with_overrides(self, **overrides: float) -> RobotParams:
        """Return a copy with some parameters replaced."""
        return replace(self, **overrides)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

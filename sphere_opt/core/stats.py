"""A result's status and counters: :class:`Status` (a str-valued Enum) and :class:`Stats`."""

from __future__ import annotations

import math
from collections.abc import Iterable, KeysView, Mapping
from dataclasses import dataclass, field, fields
from enum import Enum
from typing import Any

# IPOPT's return statuses of a converged solve: the one list every solver and check uses.
IPOPT_CONVERGED = frozenset({"Solve_Succeeded", "Solved_To_Acceptable_Level"})


class Status(str, Enum):
    """How a solve ended. ``success``: converged (and, where there is a replay, it agrees);
    ``interrupted``: stopped early (Ctrl-C, a callback), best found so far; ``failed``: the
    solver stopped without converging (IPOPT's iteration limit, restoration failure, ...);
    ``infeasible``: no feasible point found; ``diverged``: the motion became non-finite;
    ``replay_failed``: the CVODES replay could not integrate the controls;
    ``replay_disagrees``: converged, but the replay of its controls breaks the problem's
    tolerances. The solver's own code (IPOPT's return status) is ``Result.solver_status``."""

    SUCCESS = "success"
    INTERRUPTED = "interrupted"
    FAILED = "failed"
    INFEASIBLE = "infeasible"
    DIVERGED = "diverged"
    REPLAY_FAILED = "replay_failed"
    REPLAY_DISAGREES = "replay_disagrees"

    def __str__(self) -> str:
        return self.value

    @classmethod
    def of_ipopt(cls, return_status: str) -> Status:
        """The status of an IPOPT return status, before any replay check."""
        if return_status in IPOPT_CONVERGED:
            return cls.SUCCESS
        return {
            "Infeasible_Problem_Detected": cls.INFEASIBLE,
            "User_Requested_Stop": cls.INTERRUPTED,
            "Diverging_Iterates": cls.DIVERGED,
        }.get(return_status, cls.FAILED)

    @classmethod
    def coerce(cls, value: object) -> Status:
        """``value`` as a Status: itself, its value, else an IPOPT return status (:meth:`of_ipopt`)."""
        if isinstance(value, cls):
            return value
        try:
            return cls(value)
        except ValueError:
            return cls.of_ipopt(str(value))


@dataclass
class Stats:
    """A solve's counters. Times in seconds.

    wall_time_s: the whole solve. iterations: IPOPT iterations of the final solve, or GA
    generations over all runs. evaluations: GA rollouts, or IPOPT's objective evaluations.
    build_time_s: building the NLP (0 when reused). solve_time_s: the NLP solve or the
    integration. replay_time_s: the CVODES replay. seed: the random seed (GA). solver: the
    solver's own counters (e.g. ``n_variables``, ``failed_fraction``, ``warm_up``).

    As a mapping (``stats["iterations"]``, ``stats.get("warm_up")``, ``stats["k"] = v``) it reads
    and writes the fields and, for other keys, ``solver``: the keys of result.json's ``stats``.
    """

    wall_time_s: float = math.nan
    iterations: int | None = None
    evaluations: int | None = None
    build_time_s: float | None = None
    solve_time_s: float | None = None
    replay_time_s: float | None = None
    seed: int | None = None
    solver: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def typed_keys(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls) if f.name != "solver")

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Stats:
        """Stats from a flat mapping (result.json's ``stats``): known keys to fields, the rest to
        ``solver``."""
        typed = cls.typed_keys()
        out = cls(**{k: d[k] for k in typed if k in d})
        out.solver = {k: v for k, v in d.items() if k not in typed}
        if out.wall_time_s is None:
            out.wall_time_s = math.nan
        return out

    def to_dict(self) -> dict[str, Any]:
        """The flat mapping written as result.json's ``stats``: every field, then ``solver``'s."""
        return {**{k: getattr(self, k) for k in self.typed_keys()}, **self.solver}

    def __getitem__(self, key: str) -> Any:
        return getattr(self, key) if key in self.typed_keys() else self.solver[key]

    def __setitem__(self, key: str, value: Any) -> None:
        if key in self.typed_keys():
            setattr(self, key, value)
        else:
            self.solver[key] = value

    def __contains__(self, key: str) -> bool:
        return key in self.typed_keys() or key in self.solver

    def get(self, key: str, default: Any = None) -> Any:
        return self[key] if key in self else default

    def update(self, other: Mapping[str, Any] | Iterable[tuple[str, Any]] = (), **kw: Any) -> None:
        for k, v in {**dict(other), **kw}.items():
            self[k] = v

    def keys(self) -> KeysView[str]:
        return self.to_dict().keys()

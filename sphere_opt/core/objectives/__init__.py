"""The objective terms: one module per term, listed here (the registry, the one list of names).

The problem's ``Objective`` (a weight per term plus the terms' options), the problem files'
``objective`` section, the metrics, the collocation NLP's parameters and terms, and the shooting
NLP all derive from :data:`TERMS`. Adding a term: one module defining ``TERM`` (an
:class:`~.base.ObjectiveTerm`) and one line below.
"""

from __future__ import annotations

from . import effort, energy, final_time, path_error, peak_power
from .base import FORMS, ObjectiveTerm, PointQuantities

TERMS: tuple[ObjectiveTerm, ...] = (
    peak_power.TERM,
    final_time.TERM,
    effort.TERM,
    path_error.TERM,
    energy.TERM,
)


def names() -> tuple[str, ...]:
    return tuple(t.name for t in TERMS)


def get(name: str) -> ObjectiveTerm:
    for t in TERMS:
        if t.name == name:
            return t
    raise ValueError(f"unknown objective term {name!r}; choose one of {', '.join(names())}")


def options() -> tuple[tuple[str, tuple[str, ...], str], ...]:
    """Every term's options ``(name, choices, default)``, in registry order."""
    return tuple(o for t in TERMS for o in t.options)


__all__ = ["FORMS", "ObjectiveTerm", "PointQuantities", "TERMS", "get", "names", "options"]

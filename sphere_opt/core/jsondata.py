"""Plain JSON data from numpy values, the one conversion every written file uses: arrays and
numpy scalars become lists and numbers, non-finite floats become null (strict JSON)."""

from __future__ import annotations

import json
from collections.abc import Mapping
from enum import Enum
from pathlib import PurePath
from typing import Any

import numpy as np


def jsonable(o: Any) -> Any:
    """``o`` as plain JSON data: numpy arrays and scalars converted, non-finite floats None."""
    if isinstance(o, dict):
        return {str(k): jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return jsonable(o.tolist())
    if isinstance(o, (np.bool_, bool)):
        return bool(o)
    if isinstance(o, (np.integer, int)):
        return int(o)
    if isinstance(o, (np.floating, float)):
        return float(o) if np.isfinite(o) else None
    if isinstance(o, Enum):
        return o.value
    if isinstance(o, PurePath):
        return str(o)
    return o


def metrics_jsonable(m: Mapping[str, Any]) -> dict[str, Any]:
    """Metrics of one motion as JSON data: numbers as floats (an int or bool metric too, so that a
    metric's type does not depend on its value), text as text, non-finite as None."""
    out: dict[str, Any] = {}
    for k, v in m.items():
        a = np.asarray(v)
        out[k] = jsonable(a if a.dtype.kind in "US" else a.astype(float).ravel() if a.ndim else a.astype(float))
    return out


def strict_json(o: Any, indent: int | None = None) -> str:
    """Strict JSON text (no NaN or Infinity tokens: those become null), newline-terminated."""
    return json.dumps(jsonable(o), indent=indent, allow_nan=False) + "\n"

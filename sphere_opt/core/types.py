"""Type aliases of the annotations (no run-time role).

``Num``: a number or NumPy array, or a CasADi expression (SX, MX, DM): what the code written
once for both (paths, models, objective terms) takes and returns. ``Sym``: a CasADi symbolic
expression (SX or MX). Both are ``Any``: CasADi's stubs type its operators and functions per
argument class (no SX | MX unions), so narrower unions would need a cast at every call.
"""

from __future__ import annotations

from typing import Any, TypeAlias

Num: TypeAlias = Any
Sym: TypeAlias = Any

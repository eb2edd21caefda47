"""Collocation schemes: points, differentiation, continuity and quadrature coefficients.

On one interval of length h, the state is the polynomial of degree d through the interval's start
X_0 and its d collocation points X_1..X_d at normalised times tau_1..tau_d in (0, 1]:

* derivative at collocation point j: ``xdot_j = (1/h) sum_r C[r, j] X_r``;
* value at the interval end: ``X_end = sum_r D[r] X_r``;
* quadrature: ``int_0^h f dt ~ h sum_j B[j] f(X_j)``.

Legendre points are the Gauss points (order 2d, none at the ends); Radau points are the
Gauss-Radau points (order 2d - 1, the last at tau = 1), stiffly accurate.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Scheme:
    """Collocation coefficients of one scheme and degree (see the module docstring)."""

    name: str
    degree: int
    tau: np.ndarray  # (d,)
    C: np.ndarray  # (d+1, d)
    D: np.ndarray  # (d+1,)
    B: np.ndarray  # (d,)

    @property
    def ends_at_one(self) -> bool:
        """True when the last collocation point is the interval end (Radau)."""
        return bool(abs(self.tau[-1] - 1.0) < 1e-12)


def make_scheme(name: str, degree: int) -> Scheme:
    """Coefficients for ``name`` in {"legendre", "radau"} and degree >= 1."""
    if name not in ("legendre", "radau"):
        raise ValueError(f"unknown collocation scheme {name!r}; choose 'legendre' or 'radau'")
    if degree < 1:
        raise ValueError("the collocation degree must be at least 1")
    tau = ca.collocation_points(degree, name)
    C, D, B = ca.collocation_coeff(tau)
    return Scheme(name, degree, np.asarray(tau, dtype=float), np.asarray(C, dtype=float),
                  np.asarray(D, dtype=float).ravel(), np.asarray(B, dtype=float).ravel())

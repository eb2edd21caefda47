"""Minimal error coordinates of the full model's state about a reference state.

The state (13,) carries the shell's attitude as a unit quaternion: four numbers for three degrees
of freedom, so a linearisation in the state itself has a direction (the quaternion's norm) that
no controller can or should act on. The controllers work in the error (12,)::

    e = [dx, dy, dtheta (3), dlam, dxi, dwx, dwy, dwz, dlam_dot, dxi_dot]

where dtheta [rad] is the world-axes rotation vector taking the reference attitude to the
state's: q = exp(dtheta) * q_ref (to first order q = [1, dtheta / 2] * q_ref, normalised). Every
other component is a plain difference.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

NE = 12  # the error's dimension


def _quat_mul(p, r):
    """Hamilton product p r of quaternions (w, x, y, z) (CasADi or NumPy (4,))."""
    pw, pv = p[0], p[1:4]
    rw, rv = r[0], r[1:4]
    cross = ca.cross(pv, rv) if isinstance(p, (ca.SX, ca.MX)) else np.cross(pv, rv)
    w = pw * rw - (pv.T @ rv if isinstance(p, (ca.SX, ca.MX)) else pv @ rv)
    v = pw * rv + rw * pv + cross
    return ca.vertcat(w, v) if isinstance(p, (ca.SX, ca.MX)) else np.concatenate([[w], v])


def _conj(q):
    return ca.vertcat(q[0], -q[1:4]) if isinstance(q, (ca.SX, ca.MX)) else np.concatenate([[q[0]], -q[1:4]])


def retract(x_ref, e):
    """The state (13,) at error ``e`` (12,) from ``x_ref`` (13,) (CasADi)."""
    dq = ca.vertcat(1, e[2:5] / 2)
    q = _quat_mul(dq / ca.norm_2(dq), x_ref[2:6])
    return ca.vertcat(x_ref[0:2] + e[0:2], q, x_ref[6:13] + e[5:12])


def local(x_ref, x):
    """The error (12,) of the state ``x`` (13,) from ``x_ref`` (13,), CasADi or NumPy: the
    inverse of :func:`retract` to first order (exact for the other components)."""
    dq = _quat_mul(x[2:6], _conj(x_ref[2:6]))
    if isinstance(x, (ca.SX, ca.MX)):
        th = 2 * ca.sign(dq[0]) * dq[1:4]
        return ca.vertcat(x[0:2] - x_ref[0:2], th, x[6:13] - x_ref[6:13])
    th = 2 * (1.0 if dq[0] >= 0 else -1.0) * dq[1:4]
    return np.concatenate([x[0:2] - x_ref[0:2], th, x[6:13] - x_ref[6:13]])


def retract_np(x_ref: np.ndarray, e: np.ndarray) -> np.ndarray:
    """:func:`retract` in NumPy (the measurement noise is drawn in the error coordinates)."""
    dq = np.concatenate([[1.0], e[2:5] / 2])
    q = _quat_mul(dq / np.linalg.norm(dq), x_ref[2:6])
    return np.concatenate([x_ref[0:2] + e[0:2], q, x_ref[6:13] + e[5:12]])

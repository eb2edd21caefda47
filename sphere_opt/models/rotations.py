"""Rotation helpers in CasADi and NumPy: elementary rotations, quaternions, X-Y-Z Euler angles.

Quaternions are (w, x, y, z), Hamilton convention, rotating body vectors into world axes.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..core.types import Sym


def rot_x(a: Sym) -> Sym:
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))


def rot_y(a: Sym) -> Sym:
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))


def quat_to_matrix(q: Sym) -> Sym:
    """Rotation matrix of a quaternion q = (w, x, y, z), exact for any non-zero norm.

    Dividing by |q|^2 makes R orthogonal even when integration lets |q| drift.
    """
    w, x, y, z = q[0], q[1], q[2], q[3]
    n = w * w + x * x + y * y + z * z
    R = ca.vertcat(
        ca.horzcat(w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)),
        ca.horzcat(2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)),
        ca.horzcat(2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z),
    )
    return R / n


def quat_rate_world(q: Sym, omega: Sym, gain: float = 1.0) -> Sym:
    """dq/dt for an angular velocity given in world axes, with norm stabilisation.

    The term ``gain * (1 - |q|^2) q / 2`` pulls |q| back to one; it changes only the norm, which
    :func:`quat_to_matrix` divides out, so it leaves the motion itself untouched.
    """
    w, v = q[0], q[1:4]
    dq = 0.5 * ca.vertcat(-ca.dot(omega, v), w * omega + ca.cross(omega, v))
    return dq + 0.5 * gain * (1 - ca.dot(q, q)) * q


def matrix_to_euler_xyz(R: Sym) -> tuple[Sym, Sym, Sym]:
    """Intrinsic X-Y-Z Euler angles (phi, theta, psi) with R = Rx(phi) Ry(theta) Rz(psi).

    theta is in [-pi/2, pi/2]; phi and psi are wrapped to (-pi, pi]. Singular at theta = +-pi/2:
    for output only.
    """
    theta = ca.asin(ca.fmin(ca.fmax(R[0, 2], -1), 1))
    phi = ca.atan2(-R[1, 2], R[2, 2])
    psi = ca.atan2(-R[0, 1], R[0, 0])
    return phi, theta, psi


def quat_mul_np(p: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Hamilton product p r (4,) of two quaternions (w, x, y, z), NumPy."""
    w1, v1 = p[0], p[1:]
    w2, v2 = r[0], r[1:]
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def quat_matrix_np(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of the quaternion q (4,) (w, x, y, z), normalised first, NumPy."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z],
        ]
    )


def euler_xyz_to_quat(phi: float, theta: float, psi: float) -> np.ndarray:
    """Quaternion (w, x, y, z) of R = Rx(phi) Ry(theta) Rz(psi), as a NumPy array (4,)."""

    def axis_quat(axis: int, a: float) -> np.ndarray:
        q = np.zeros(4)
        q[0] = np.cos(a / 2)
        q[1 + axis] = np.sin(a / 2)
        return q

    return quat_mul_np(quat_mul_np(axis_quat(0, phi), axis_quat(1, theta)), axis_quat(2, psi))

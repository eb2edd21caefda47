"""The shell's attitude as a boundary condition: target quaternions and the geodesic error.

Quaternions are (w, x, y, z), Hamilton convention, rotating body vectors into world axes (as
``sphere_opt.models.rotations``). q and -q are the same attitude: every function here is
invariant under either sign.

* :func:`quaternion`: a unit quaternion (4,) from a quaternion, a rotation matrix (3, 3) or an
  axis-angle pair;
* :func:`geodesic_angle`: the angle [rad] of the rotation from one attitude to another, in
  [0, pi], 2 atan2(|v|, |w|) of the relative quaternion (no NaN at zero error, unlike
  2 acos(|<q, q_T>|), whose derivative is infinite there);
* :func:`error_rows`: the NLPs' rows, the vector part of conj(q_T) q (3,): zero exactly when
  q = +-|q| q_T, linear in q, and of full rank 3 at the solution (a scalar such as
  1 - <q, q_T>^2 has a zero gradient there, which IPOPT's equality handling does not tolerate).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .errors import ConfigError

QUAT_NAMES = ("qw", "qx", "qy", "qz")  # the full model's report of the unit attitude quaternion


def _unit(q: np.ndarray, where: str) -> np.ndarray:
    n = float(np.linalg.norm(q))
    if not np.all(np.isfinite(q)) or not n > 1e-9:
        raise ConfigError(f"{where}: a quaternion must be finite and non-zero, got {q.tolist()}")
    if abs(n - 1.0) > 1e-6:
        raise ConfigError(f"{where}: a quaternion must have norm 1 (to 1e-6), got norm {n:.9g}")
    out: np.ndarray = q / n
    return out


def from_matrix(R: np.ndarray, where: str = "attitude.matrix") -> np.ndarray:
    """Unit quaternion (4,) of a rotation matrix R (3, 3) (orthonormal with det +1, to 1e-6)."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise ConfigError(f"{where}: expected a finite 3 x 3 matrix, got shape {R.shape}")
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or not abs(np.linalg.det(R) - 1.0) < 1e-6:
        raise ConfigError(f"{where}: not a rotation matrix (R^T R = I and det R = +1, to 1e-6)")
    # Shepperd's method: divide by the largest of the four candidates (never by a small number)
    tr = np.trace(R)
    cands = [tr, R[0, 0], R[1, 1], R[2, 2]]
    k = int(np.argmax(cands))
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    else:
        i, j, m = k - 1, k % 3, (k + 1) % 3
        s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[m, m])
        q = np.zeros(4)
        q[0] = (R[m, j] - R[j, m]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + m] = (R[m, i] + R[i, m]) / s
    out: np.ndarray = q / np.linalg.norm(q)
    return out


def from_axis_angle(axis: Sequence[float], angle: float, where: str = "attitude.axis_angle") -> np.ndarray:
    """Unit quaternion (4,) of a rotation by ``angle`` [rad] about ``axis`` (3,) (any non-zero length)."""
    a = np.asarray(axis, dtype=float)
    n = float(np.linalg.norm(a))
    if a.shape != (3,) or not np.all(np.isfinite(a)) or not n > 1e-12:
        raise ConfigError(f"{where}.axis: expected 3 finite numbers, not all zero, got {a.tolist()}")
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * a / n])


def quaternion(spec: Any, where: str = "attitude") -> np.ndarray:
    """A unit quaternion (4,) from ``spec``: a quaternion (4,) of norm 1, a rotation matrix
    (3, 3), or a mapping with exactly one of ``quaternion``, ``matrix``, ``axis_angle``
    ({axis: (3,), angle: [rad]} or {axis, angle_deg: [deg]}). ConfigError naming ``where``."""
    if isinstance(spec, Mapping):
        keys = [k for k in ("quaternion", "matrix", "axis_angle") if spec.get(k) is not None]
        if len(keys) != 1 or set(spec) - {"quaternion", "matrix", "axis_angle"}:
            raise ConfigError(f"{where}: give exactly one of quaternion, matrix, axis_angle, got {sorted(spec)}")
        (k,) = keys
        if k == "axis_angle":
            aa = spec[k]
            if not isinstance(aa, Mapping):
                aa = dict(aa)
            has = [n for n in ("angle", "angle_deg") if aa.get(n) is not None]
            if len(has) != 1:
                raise ConfigError(f"{where}.axis_angle: give exactly one of angle [rad], angle_deg [deg]")
            ang = float(aa["angle"]) if has[0] == "angle" else np.deg2rad(float(aa["angle_deg"]))
            return from_axis_angle(aa["axis"], ang, f"{where}.axis_angle")
        return quaternion(spec[k], f"{where}.{k}")
    a = np.asarray(spec, dtype=float)
    if a.shape == (4,):
        return _unit(a, where)
    if a.shape == (3, 3):
        return from_matrix(a, where)
    raise ConfigError(f"{where}: expected a quaternion (4,), a rotation matrix (3, 3) or a mapping, got {a.shape}")


def relative(q_target: np.ndarray, q: np.ndarray) -> np.ndarray:
    """conj(q_target) q, (4,) or (4, ...) for q (4, ...): the rotation left from q to the target."""
    wT, vT = q_target[0], np.asarray(q_target[1:])
    w, v = q[0], q[1:]
    vT_b = vT.reshape((3,) + (1,) * (np.ndim(v) - 1))
    vec = wT * v - w * vT_b - np.cross(vT_b, v, axis=0)
    return np.concatenate([[wT * w + np.sum(vT_b * v, axis=0)], vec], axis=0)


def geodesic_angle(q_target: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The angle [rad] in [0, pi] between attitudes q (4, ...) (any non-zero norm) and the unit
    q_target (4,): 2 atan2(|vec|, |w|) of :func:`relative`, the same for +-q."""
    r = relative(np.asarray(q_target, dtype=float), np.asarray(q, dtype=float))
    out: np.ndarray = 2.0 * np.arctan2(np.linalg.norm(r[1:], axis=0), np.abs(r[0]))
    return out


def error_rows(q_target: Sequence[float], q: Any) -> Any:
    """The vector part of conj(q_target) q (3,) for a CasADi (or NumPy) q (4,): the NLPs' rows
    of a target attitude, each = 0 (module docstring); their norm is |q| sin(angle / 2)."""
    import casadi as ca

    wT, vT = float(q_target[0]), ca.DM([float(c) for c in q_target[1:]])
    w, v = q[0], q[1:4]
    return wT * v - w * vT - ca.cross(vT, v)

"""The Premium 1.5's Table 1 as a D-H chain, and the map between the paper's theta and the URDF's q.

theta = (theta1, theta2, theta3) are the paper's motor angles (theta3 absolute);
q = (theta1, theta2, theta3 - theta2) are the URDF's joint coordinates (relative elbow)::

    q = T theta,  T = [[1, 0, 0], [0, 1, 0], [0, -1, 1]];  tau_theta = T^T tau_q.

Frames, units and ordering: docs/conventions.md.
"""

from __future__ import annotations

import numpy as np

from .checks import as_vec3
from .device_data import DeviceData, DHRowSpec, load_device_data
from .dh import DHRow, chain_transforms

__all__ = [
    "T_THETA_TO_Q",
    "theta_to_q",
    "q_to_theta",
    "theta_to_q_fast",
    "q_to_theta_fast",
    "torque_q_to_theta_fast",
    "dh_rows",
    "frames_in_spatial",
    "tool_pose",
]

#: q = T_THETA_TO_Q @ theta (the URDF's elbow angle is theta3 - theta2).
T_THETA_TO_Q = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 1.0]])
T_THETA_TO_Q.setflags(write=False)


def theta_to_q(theta) -> np.ndarray:
    """URDF joint coordinates q = (theta1, theta2, theta3 - theta2) of the paper's theta, shape (..., 3)."""
    theta = as_vec3(theta, "theta")
    return theta @ T_THETA_TO_Q.T


def q_to_theta(q) -> np.ndarray:
    """The paper's theta = (q1, q2, q2 + q3) of the URDF's q, shape (..., 3)."""
    q = as_vec3(q, "q")
    return np.stack([q[..., 0], q[..., 1], q[..., 1] + q[..., 2]], axis=-1)


def theta_to_q_fast(theta) -> np.ndarray:
    """q = T theta for one state (3,), unchecked (1 kHz loops): (theta1, theta2, theta3 - theta2)."""
    return np.array((theta[0], theta[1], theta[2] - theta[1]))


def q_to_theta_fast(q) -> np.ndarray:
    """theta = T^-1 q for one state (3,), unchecked: (q1, q2, q2 + q3)."""
    return np.array((q[0], q[1], q[1] + q[2]))


def torque_q_to_theta_fast(tau_q) -> np.ndarray:
    """tau_theta = T^T tau_q for one state (3,), unchecked: (tau1, tau2 - tau3, tau3)."""
    return np.array((tau_q[0], tau_q[1] - tau_q[2], tau_q[2]))


def _row_in_q(spec: DHRowSpec, lengths: dict[str, float]) -> tuple[DHRow, int | None]:
    """A Table 1 row as a numeric D-H row in q, and the index of its joint (None if fixed)."""
    coef_q = np.asarray(spec.theta) @ np.linalg.inv(T_THETA_TO_Q)  # theta_i = coef . theta = coef_q . q
    nz = np.flatnonzero(np.abs(coef_q) > 1e-15)
    l12 = np.array([lengths["l1"], lengths["l2"]])
    a, d = float(np.dot(spec.a, l12)), float(np.dot(spec.d, l12))
    if nz.size == 0:
        return DHRow(spec.alpha, a, spec.theta_offset, d, joint="fixed"), None
    if nz.size != 1 or not np.isclose(coef_q[nz[0]], 1.0):
        raise ValueError(f"Table 1 row {spec.frame}: theta is not one URDF joint angle q_k (coefficients {coef_q})")
    return DHRow(spec.alpha, a, spec.theta_offset, d, joint="revolute"), int(nz[0])


def dh_rows(data: DeviceData | None = None, length_set: str = "default") -> list[DHRow]:
    """Table 1 as numeric rows in q: row 0 ({s} to frame 0, fixed), 1..3 (q1..q3), tool (fixed)."""
    data = data or load_device_data()
    lengths = data.lengths(length_set)
    rows, joints = zip(*(_row_in_q(s, lengths) for s in data.dh_rows))
    if [j for j in joints if j is not None] != [0, 1, 2]:
        raise ValueError(f"Table 1 rows must drive q1, q2, q3 in order, got {joints}")
    return list(rows)


def frames_in_spatial(theta, data: DeviceData | None = None, length_set: str = "default") -> np.ndarray:
    """Poses of frames 0, 1, 2, 3 and tool in the spatial frame {s}, shape (..., 5, 4, 4) (Table 1)."""
    return chain_transforms(dh_rows(data, length_set), theta_to_q(theta), "modified")


def tool_pose(theta, data: DeviceData | None = None, length_set: str = "default") -> np.ndarray:
    """Pose of the tool frame {t} in {s} from Table 1, shape (..., 4, 4); equals eq. (2)-(4)."""
    return frames_in_spatial(theta, data, length_set)[..., -1, :, :]

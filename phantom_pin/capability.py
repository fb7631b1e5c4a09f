"""Force capability of the Premium 1.5: the largest tool force available in every direction (docs/device.md).

A tool force F [N] at the tool point needs the joint torques tau = J_p^T F on theta (statics, the transpose
of p_dot = J_p dtheta). Each motor i limits its own theta_i: |tau_i + c_i| <= b_i, with b_i the limit on
theta_i (ratio x the Maxon RE 25's nominal torque, continuous, or its stall torque, peak) and c_i the
torque that is already spent (gravity and friction compensation; 0 for the bare capability). So the set of
feasible forces is an intersection of three slabs, a parallelepiped (the image of the torque box through
J_p^-T), not an ellipsoid. Write a_i for row i of J_p^T (column i of J_p: the tool-point velocity per unit
dtheta_i).

**The largest ball centred at F = 0 inside it.** The ball of radius R lies in slab i iff both
max_{|F| <= R} a_i . F + c_i = R |a_i| + c_i <= b_i and min_{|F| <= R} a_i . F + c_i = -R |a_i| + c_i >= -b_i,
i.e. iff R |a_i| <= b_i - |c_i|; it lies in the intersection iff it lies in every slab, so

    R = min_i (b_i - |c_i|) / |a_i|        (0 if some |c_i| >= b_i: then no force is left in some direction).

It is exact, not a bound, and it is also the smallest over directions u of the largest force along u (the
direction u = sgn(c_i) a_i / |a_i| of the limiting joint attains it). tests/test_capability.py checks it
against the facets of the convex hull of the mapped torque box and against 20 000 sampled directions.

**The levers.** In the tool frame the columns of J_p are r e_x, l1 (0, cos(t2 - t3), -sin(t2 - t3)) and
l2 e_z (the linear rows of the body Jacobian J^b, eq. (6): v_b = R^T p_dot), so |a_1| = r = l1 cos t2 + l2 sin t3 (the turret turns the
tool point on a circle of radius r), |a_2| = l1 (theta2 with theta3 held translates the forearm with the
elbow) and |a_3| = l2 (theta3 turns the forearm about the elbow). Only the turret's lever depends on the pose.

Every number comes from the data file (limits from :mod:`phantom_description.actuation`, lengths l1, l2 of the
closed form, Table 2 for the compensation torques). Frames and angles: docs/conventions.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from phantom_description.actuation import load_actuation
from phantom_description.checks import as_positive_int, as_vec3
from phantom_description.device_data import load_device_data
from phantom_description.errors import ArgumentError
from phantom_description.limits import as_parallelogram_limits, as_theta_limits

from . import closed_form as cf

#: The drives of the packaged data file: limits on theta, ratio x nominal (continuous) or stall (peak) torque.
_ACTUATION = load_actuation()

__all__ = [
    "force_capability",
    "joint_force_bounds",
    "limiting_joint",
    "directional_force_limit",
    "compensation_torque",
    "capability_grid",
    "WorstCase",
    "worst_case",
]


def _limits(peak) -> np.ndarray:
    if not isinstance(peak, (bool, np.bool_)):
        raise TypeError(f"peak must be True or False, got {peak!r}")
    return _ACTUATION.torque_limit("peak" if peak else "continuous")


def _jacobian_p(theta: np.ndarray) -> np.ndarray:
    """J_p (..., 3, 3) in {s}, vectorised: R J^b_v (eq. 3 and eq. 6; v_b = R^T p_dot is the tool point's velocity
    in {t}). The same matrix as phantom_pin.model.FastModel.tool_point_jacobian (Pinocchio), tests compare them."""
    R = cf.forward_kinematics(theta)[..., :3, :3]
    return R @ cf.body_jacobian(theta)[..., :3, :]


def joint_force_bounds(theta, peak: bool = False, *, offset=None) -> np.ndarray:
    """Per joint, the largest ball radius that motor i alone allows [N] (..., 3): (b_i - |c_i|)^+ / |a_i|.

    :func:`force_capability` is their minimum, :func:`limiting_joint` its argument (module docstring).
    """
    b = _limits(peak)
    theta = as_vec3(theta, "theta")
    # |a_i| = norm of column i of J_p = of column i of J^b_v (R is a rotation): r, l1, l2
    lever = np.linalg.norm(cf.body_jacobian(theta)[..., :3, :], axis=-2)
    c = np.zeros(3) if offset is None else np.abs(as_vec3(offset, "offset"))
    return np.maximum(b - c, 0.0) / lever


def _radius_and_joint(theta, peak, offset) -> tuple[np.ndarray, np.ndarray]:
    per_joint = joint_force_bounds(theta, peak, offset=offset)
    return np.min(per_joint, axis=-1), np.argmin(per_joint, axis=-1) + 1


def force_capability(theta, peak: bool = False, *, offset=None) -> np.ndarray:
    """Isotropic force capability [N] at theta (..., 3) -> (...): the radius of the largest ball of tool forces F
    whose joint torques J_p^T F stay within the motors' limits, min_i (b_i - |c_i|) / |a_i| (module docstring).

    ``peak=False``: continuous limits (ratio x nominal torque, data file ``motor.nominal_torque``);
    ``peak=True``: peak limits (ratio x stall torque). ``offset``: joint torques [N m] (..., 3) already spent
    (e.g. :func:`compensation_torque`); None (default) for the bare capability. 0 where an offset alone
    exceeds a limit.
    """
    return _radius_and_joint(theta, peak, offset)[0]


def limiting_joint(theta, peak: bool = False, *, offset=None) -> np.ndarray:
    """Which motor (1, 2 or 3) sets :func:`force_capability` at theta (..., 3) -> (...) int."""
    return _radius_and_joint(theta, peak, offset)[1]


def directional_force_limit(theta, direction, peak: bool = False, *, offset=None) -> np.ndarray:
    """Largest force [N] the tool can exert along ``direction`` u (..., 3) in {s} at theta (..., 3).

    ``direction`` is any non-zero vector (normalised here, without overflow for huge entries).

    The largest s >= 0 with -b_i <= s a_i . u + c_i <= b_i for every joint: min over joints with
    k_i = a_i . u != 0 of (b_i - c_i) / k_i (k_i > 0) or (b_i + c_i) / -k_i (k_i < 0). Here ``offset`` c is
    signed (the torque spent, not its magnitude); 0 where |c_i| > b_i. The vendor's 8.5 N is this at theta = 0
    along z_s with peak limits (docs/device.md).
    """
    b = _limits(peak)
    theta = as_vec3(theta, "theta")
    u = as_vec3(direction, "direction")
    scale = np.max(np.abs(u), axis=-1, keepdims=True)  # the largest entry first: the norm of u / scale is in [1, 3]
    if np.any(scale == 0.0):
        k = int(np.flatnonzero(scale.ravel() == 0.0)[0])
        raise ValueError(f"direction must be non-zero, got (0, 0, 0) at flat index {k}")
    u = u / scale
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)
    c = np.zeros(3) if offset is None else as_vec3(offset, "offset")
    k = np.einsum("...ji,...j->...i", _jacobian_p(theta), u)  # a_i . u = (J_p^T u)_i
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(k > 0, (b - c) / k, np.where(k < 0, (b + c) / -k, np.inf))
    s = np.where(np.abs(c) > b, 0.0, s)
    return np.maximum(np.min(s, axis=-1), 0.0)


def compensation_torque(theta, coulomb: bool = True) -> np.ndarray:
    """Worst-case magnitude [N m] (..., 3) of what gravity and friction compensation spend at theta.

    |N(theta)| (gravity, eq. (7) with Table 2's pi11, pi12) plus, with ``coulomb``, Table 2's Coulomb
    torques pi13..pi15 (their sign follows the motion, so the worst case adds them). The viscous term
    depends on speed and is not included (Table 2's is negative: docs/friction.md).
    """
    theta = as_vec3(theta, "theta")
    g = np.abs(cf.gravity(theta))
    return g + cf.PI[12:15] if coulomb else g


#: Most grid points per axis of :func:`capability_grid` (n^3 poses: 215 gives 1e7, MAX_BATCH_STATES).
MAX_GRID = 215


def capability_grid(n: int = 25, theta_limits=None, parallelogram_limits=None) -> np.ndarray:
    """theta (N, 3) of an n x n x n grid over the joint-limit box, the parallelogram-feasible ones (data file
    limits by default), bounds included: the grid on which the workspace map and its worst case are taken."""
    data = load_device_data()
    lim = as_theta_limits(data.theta_limits if theta_limits is None else theta_limits)
    par = as_parallelogram_limits(data.parallelogram_limits if parallelogram_limits is None else parallelogram_limits)
    n = as_positive_int(n, "n", MAX_GRID, " (grid points per axis; n^3 poses)")
    if n < 2:
        raise ArgumentError(f"n must be an integer >= 2 (grid points per axis), got {n}")
    g = [np.linspace(lo, hi, n) for lo, hi in lim]
    th = np.stack([a.ravel() for a in np.meshgrid(*g, indexing="ij")], axis=-1)
    d = th[:, 1] - th[:, 2]
    return th[(d >= par[0]) & (d <= par[1])]


@dataclass(frozen=True)
class WorstCase:
    """The pose of least isotropic capability over the joint limits: ``force`` [N], ``theta`` (3,) [rad],
    ``joint`` (the limiting motor, 1..3)."""

    force: float
    theta: np.ndarray
    joint: int


def worst_case(peak: bool = False, compensated: bool = False, n: int = 25, refine: int = 4) -> WorstCase:
    """Least :func:`force_capability` over the data file's joint and parallelogram limits.

    An n^3 grid (:func:`capability_grid`), then ``refine`` rounds of a 9^3 grid over +-1 step around the best
    point (clipped to the limits), each shrinking the step 4 x. ``compensated``: with the offset
    :func:`compensation_torque` (gravity and Coulomb). Converges to the grid step / 4^refine (0.7 deg / 256
    by default); tests compare it with the closed form b_1 / r_max.
    """
    data = load_device_data()
    lim, par = data.theta_limits, data.parallelogram_limits

    def f(th):
        return _radius_and_joint(th, peak, compensation_torque(th) if compensated else None)

    th = capability_grid(n)
    step = (lim[:, 1] - lim[:, 0]) / (n - 1)
    for _ in range(refine + 1):
        r, _j = f(th)
        best = th[int(np.argmin(r))]
        g = [np.clip(np.linspace(best[i] - step[i], best[i] + step[i], 9), lim[i, 0], lim[i, 1]) for i in range(3)]
        cand = np.stack([a.ravel() for a in np.meshgrid(*g, indexing="ij")], axis=-1)
        d = cand[:, 1] - cand[:, 2]
        th = np.vstack([best[None], cand[(d >= par[0]) & (d <= par[1])]])
        step = step / 4.0
    r, j = f(th)
    k = int(np.argmin(r))
    return WorstCase(float(r[k]), th[k].copy(), int(j[k]))

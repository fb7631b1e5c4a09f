"""The paper's equations as vectorised numpy code: kinematics eq. (3)-(6), dynamics eq. (7)-(17).

Every function takes the paper's angles ``theta = (theta1, theta2, theta3)`` (theta3 ABSOLUTE, radians)
with shape (..., 3) and broadcasts over the leading axes; a million states are one call. SI units.
Frames, angle conventions and the (v; w) twist ordering: docs/conventions.md. Corrections of the
printed equations: docs/errata.md (E1-E5). Closed forms are valid for any angle; joint limits are
applied only by :func:`inverse_kinematics`.

Where is eq. (N)?  grep "eq. (N)" in this file.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from phantom_description.base_parameters import _as_pi, friction_parameters
from phantom_description.checks import as_vec3
from phantom_description.device_data import load_device_data
from phantom_description.errors import ArgumentTypeError, JointLimitError
from phantom_description.limits import as_limit_tol, as_parallelogram_limits, as_theta_limits, within_limits

from .friction import friction_torque

__all__ = [
    "L1",
    "L2",
    "PI",
    "PI_NAMES",
    "forward_kinematics",
    "spatial_jacobian",
    "body_jacobian",
    "regressor_dynamic",
    "regressor_friction",
    "regressor",
    "inverse_dynamics",
    "mass_matrix",
    "coriolis_matrix",
    "gravity",
    "inverse_kinematics",
]

_DATA = load_device_data()
_LENGTHS = _DATA.lengths("default")
#: Upper arm l1 and forearm l2 [m] (data file, length set 'default'; Table 2 was computed with them).
L1: float = _LENGTHS["l1"]
L2: float = _LENGTHS["l2"]
#: Table 2 in SI (18 values): pi1..pi12 eq. (10a)-(10l), Coulomb pi13..15 [N m], viscous pi16..18 [N m s/rad].
PI: np.ndarray = _DATA.pi_table2.copy()
PI.setflags(write=False)
PI_NAMES: tuple[str, ...] = tuple(f"pi{k}" for k in range(1, 19))


# --- input checking ----------------------------------------------------------------------------------------


def _states(**arrays) -> list[np.ndarray]:
    """Check (..., 3) arrays and broadcast them to one leading shape; errors name the argument."""
    xs = {k: as_vec3(v, k) for k, v in arrays.items()}
    try:
        shape = np.broadcast_shapes(*(x.shape for x in xs.values()))
    except ValueError:
        shapes = ", ".join(f"{k} {x.shape}" for k, x in xs.items())
        raise ValueError(f"shapes do not broadcast: {shapes}") from None
    return [np.broadcast_to(x, shape) for x in xs.values()]


def _pi(pi) -> np.ndarray:
    """pi checked: 18 finite reals (phantom_description.base_parameters' validator)."""
    return _as_pi(pi, (18,), batch=False)


#: Largest accepted link length [m] (a desk-top arm: 0.2 m; beyond 10 m a unit slip, e.g. mm for m).
MAX_LENGTH = 10.0


def _length(x, name: str) -> float:
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise ArgumentTypeError(f"{name} must be a positive finite length [m], got {type(x).__name__} {x!r}")
    v = float(x)
    if not (np.isfinite(v) and 0.0 < v <= MAX_LENGTH):
        raise ValueError(f"{name} must be a positive finite length [m] up to {MAX_LENGTH:g} m, got {x!r}")
    return v


def _l12(l1, l2, lengths) -> tuple[float, float]:
    """(l1, l2) from explicit values, a lengths dict / data-file set name, or the defaults."""
    if lengths is not None:
        if l1 is not None or l2 is not None:
            raise ValueError("lengths: give either lengths= or l1=/l2=, not both")
        if isinstance(lengths, str):
            lengths = _DATA.lengths(lengths)
        try:
            l1, l2 = lengths["l1"], lengths["l2"]
        except (TypeError, KeyError, IndexError):
            raise ValueError(f"lengths must be a length-set name or a mapping with 'l1' and 'l2', got {lengths!r}") from None
    return _length(L1 if l1 is None else l1, "l1"), _length(L2 if l2 is None else l2, "l2")


# --- kinematics -----------------------------------------------------------------------------------------------


def forward_kinematics(theta, l1=None, l2=None, *, lengths=None) -> np.ndarray:
    """Pose of the tool frame {t} in the spatial frame {s}, eq. (2)-(4): shape (..., 4, 4).

    ``R(theta)`` is eq. (3), ``p(theta)`` eq. (4). Lengths default to :data:`L1`, :data:`L2`;
    ``lengths`` may be a data-file length-set name (``'cad'``) or a mapping with ``l1``, ``l2``.
    Eq. (3)-(4) are as printed (Table 1 reproduces them with eq. (1) corrected, errata E1).
    """
    (theta,) = _states(theta=theta)
    l1, l2 = _l12(l1, l2, lengths)
    s1, c1 = np.sin(theta[..., 0]), np.cos(theta[..., 0])
    s2, c2 = np.sin(theta[..., 1]), np.cos(theta[..., 1])
    s3, c3 = np.sin(theta[..., 2]), np.cos(theta[..., 2])
    r = l1 * c2 + l2 * s3
    T = np.zeros(theta.shape[:-1] + (4, 4))
    T[..., 0, 0], T[..., 0, 1], T[..., 0, 2] = c1, -s1 * s3, s1 * c3
    T[..., 1, 1], T[..., 1, 2] = c3, s3
    T[..., 2, 0], T[..., 2, 1], T[..., 2, 2] = -s1, -c1 * s3, c1 * c3
    T[..., 0, 3] = s1 * r
    T[..., 1, 3] = l2 + l1 * s2 - l2 * c3
    T[..., 2, 3] = -l1 + c1 * r
    T[..., 3, 3] = 1.0
    return T


def spatial_jacobian(theta, l1=None, l2=None, *, lengths=None) -> np.ndarray:
    """Spatial manipulator Jacobian J^s(theta), eq. (5): shape (..., 6, 3), rows (v; w).

    V^s = J^s theta_dot with w the angular velocity of {t} in {s} and v = p_dot - w x p. Eq. (5) is
    correct as printed (checked symbolically against eq. (3)-(4), tests/test_closed_form.py).
    """
    (theta,) = _states(theta=theta)
    l1, l2 = _l12(l1, l2, lengths)
    s1, c1 = np.sin(theta[..., 0]), np.cos(theta[..., 0])
    s2, c2 = np.sin(theta[..., 1]), np.cos(theta[..., 1])
    J = np.zeros(theta.shape[:-1] + (6, 3))
    J[..., 0, 0] = l1
    J[..., 4, 0] = 1.0
    J[..., 0, 1] = -l1 * s1 * s2
    J[..., 1, 1] = l1 * c2
    J[..., 2, 1] = -l1 * c1 * s2
    J[..., 0, 2] = s1 * (l2 + l1 * s2)
    J[..., 1, 2] = l1 * (c1 - c2)
    J[..., 2, 2] = c1 * (l2 + l1 * s2)
    J[..., 3, 2] = -c1
    J[..., 5, 2] = s1
    return J


def body_jacobian(theta, l1=None, l2=None, *, lengths=None) -> np.ndarray:
    """Body manipulator Jacobian J^b(theta) = Ad_{g^-1} J^s, eq. (6) as recovered (errata E2): (..., 6, 3).

    Rows (v; w) in the axes of {t}: v_b = R^T p_dot, w_b = R^T w_s. With r = l1 cos t2 + l2 sin t3:
    J^b = [[r, 0, 0], [0, l1 cos(t2-t3), 0], [0, -l1 sin(t2-t3), l2], [0, 0, -1], [cos t3, 0, 0], [sin t3, 0, 0]].
    """
    (theta,) = _states(theta=theta)
    l1, l2 = _l12(l1, l2, lengths)
    t2, t3 = theta[..., 1], theta[..., 2]
    J = np.zeros(theta.shape[:-1] + (6, 3))
    J[..., 0, 0] = l1 * np.cos(t2) + l2 * np.sin(t3)
    J[..., 1, 1] = l1 * np.cos(t2 - t3)
    J[..., 2, 1] = -l1 * np.sin(t2 - t3)
    J[..., 2, 2] = l2
    J[..., 3, 2] = -1.0
    J[..., 4, 0] = np.cos(t3)
    J[..., 5, 0] = np.sin(t3)
    return J


# --- dynamics: the regressor eq. (9a)-(9c), (13), (16) --------------------------------------------------------


def _yd_entries(t2, t3, dq, ddq, sin: Callable, cos: Callable) -> dict[tuple[int, int], object]:
    """Non-zero entries y_ik of Y_d, eq. (9a)-(9c) corrected (errata E3, E4, E5); keys are 1-based (i, k).

    Written once for numpy and sympy alike (``sin``/``cos`` passed in), so the symbolic test checks this
    very expression against the Lagrangian. ``dq``, ``ddq`` are (dtheta1, dtheta2, dtheta3) and the
    accelerations, as sequences.
    """
    dq1, dq2, dq3 = dq
    ddq1, ddq2, ddq3 = ddq
    S2, C2 = sin(2 * t2), cos(2 * t2)
    S3, C3 = sin(2 * t3), cos(2 * t3)
    s2, c2, s3, c3 = sin(t2), cos(t2), sin(t3), cos(t3)
    s23, c23 = sin(t2 - t3), cos(t2 - t3)
    y12 = (1 + C3) * ddq1 - 2 * S3 * dq1 * dq3
    y13 = (1 - C3) * ddq1 + 2 * S3 * dq1 * dq3
    y15 = (1 + C2) * ddq1 - 2 * S2 * dq1 * dq2
    y16 = (1 - C2) * ddq1 + 2 * S2 * dq1 * dq2
    return {
        # row 1, eq. (9a); y18 = y15 and y19 = y13 as printed; y110 printed with the label "y10" (E3)
        (1, 2): y12, (1, 3): y13, (1, 5): y15, (1, 6): y16, (1, 7): ddq1, (1, 8): y15, (1, 9): y13,
        (1, 10): 2 * c2 * s3 * ddq1 - 2 * s2 * s3 * dq1 * dq2 + 2 * c2 * c3 * dq1 * dq3,
        # row 2, eq. (9b)
        (2, 4): ddq2, (2, 5): S2 * dq1**2, (2, 6): -S2 * dq1**2, (2, 8): 2 * ddq2 + S2 * dq1**2,
        (2, 10): -s23 * ddq3 + s2 * s3 * dq1**2 + c23 * dq3**2,
        (2, 11): c2,
        # row 3, eq. (9c); y31 printed "ddtheta" (E4); y310's dtheta2^2 term printed with + (E5)
        (3, 1): ddq3, (3, 2): S3 * dq1**2, (3, 3): -S3 * dq1**2, (3, 9): 2 * ddq3 - S3 * dq1**2,
        (3, 10): -s23 * ddq2 - c2 * c3 * dq1**2 - c23 * dq2**2,
        (3, 12): s3,
    }


def _fill_yd(Y: np.ndarray, theta: np.ndarray, dtheta: np.ndarray, ddtheta: np.ndarray) -> None:
    """Write Y_d into Y[..., :, :12] (Y zero-initialised)."""
    dq = [dtheta[..., i] for i in range(3)]
    ddq = [ddtheta[..., i] for i in range(3)]
    for (i, k), v in _yd_entries(theta[..., 1], theta[..., 2], dq, ddq, np.sin, np.cos).items():
        Y[..., i - 1, k - 1] = v


def _fill_yf(Y: np.ndarray, dtheta: np.ndarray, offset: int) -> None:
    """Write Y_f into Y[..., :, offset:offset + 6] (Y zero-initialised)."""
    for i in range(3):
        Y[..., i, offset + i] = np.sign(dtheta[..., i])
        Y[..., i, offset + 3 + i] = dtheta[..., i]


def regressor_dynamic(theta, dtheta, ddtheta) -> np.ndarray:
    """Dynamic regressor Y_d(theta, dtheta, ddtheta) of eq. (8), entries eq. (9a)-(9c): shape (..., 3, 12).

    tau_d = Y_d pi_d with pi_d = pi1..pi12 of eq. (10a)-(10l). Corrected per errata E3 (label y10 is
    y110), E4 (y31 = ddtheta3), E5 (y310 has -cos(t2-t3) dtheta2^2). Length-free: lengths are in pi.
    """
    theta, dtheta, ddtheta = _states(theta=theta, dtheta=dtheta, ddtheta=ddtheta)
    Y = np.zeros(theta.shape[:-1] + (3, 12))
    _fill_yd(Y, theta, dtheta, ddtheta)
    return Y


def regressor_friction(dtheta) -> np.ndarray:
    """Friction regressor Y_f(dtheta) of eq. (12)-(13): shape (..., 3, 6), columns pi13..pi18 of eq. (14).

    Coulomb columns sgn(dtheta_i) (numpy sign: sgn(0) = 0), viscous columns dtheta_i.
    """
    (dtheta,) = _states(dtheta=dtheta)
    Y = np.zeros(dtheta.shape[:-1] + (3, 6))
    _fill_yf(Y, dtheta, 0)
    return Y


def regressor(theta, dtheta, ddtheta) -> np.ndarray:
    """Full regressor Y = [Y_d  Y_f] of eq. (15)-(16): shape (..., 3, 18); tau = Y pi (eq. 15).

    Columns 1-12 as :func:`regressor_dynamic` (eq. 9a-9c, errata E3-E5), 13-18 as :func:`regressor_friction`.
    """
    theta, dtheta, ddtheta = _states(theta=theta, dtheta=dtheta, ddtheta=ddtheta)
    Y = np.zeros(theta.shape[:-1] + (3, 18))
    _fill_yd(Y, theta, dtheta, ddtheta)
    _fill_yf(Y, dtheta, 12)
    return Y


# --- dynamics: M, C, N of eq. (7) in closed form ---------------------------------------------------------------


def _mcn_terms(theta: np.ndarray, p: np.ndarray) -> dict[str, np.ndarray]:
    """Scalars of M, dM and N (eq. 7) equal to Y_d pi (eq. 8-10); 0-based pi index p[k-1] = pi_k.

    M11 = A(theta), M22 = pi4 + 2 pi8, M33 = pi1 + 2 pi9, M23 = -pi10 sin(t2 - t3), M12 = M13 = 0;
    a2 = dA/dt2, a3 = dA/dt3, b = pi10 cos(t2 - t3) = -dM23/dt2 = dM23/dt3; N = (0, pi11 cos t2, pi12 sin t3).
    """
    t2, t3 = theta[..., 1], theta[..., 2]
    s2, c2, s3, c3 = np.sin(t2), np.cos(t2), np.sin(t3), np.cos(t3)
    b2 = p[4] - p[5] + p[7]  # cos(2 t2) amplitude of M11
    b3 = p[1] - p[2] - p[8]  # cos(2 t3) amplitude of M11
    a0 = p[1] + p[2] + p[4] + p[5] + p[6] + p[7] + p[8]
    return {
        "M11": a0 + b2 * np.cos(2 * t2) + b3 * np.cos(2 * t3) + 2 * p[9] * c2 * s3,
        "M22": np.broadcast_to(p[3] + 2 * p[7], t2.shape),
        "M33": np.broadcast_to(p[0] + 2 * p[8], t2.shape),
        "M23": -p[9] * np.sin(t2 - t3),
        "a2": -2 * b2 * np.sin(2 * t2) - 2 * p[9] * s2 * s3,
        "a3": -2 * b3 * np.sin(2 * t3) + 2 * p[9] * c2 * c3,
        "b": p[9] * np.cos(t2 - t3),
        "N2": p[10] * c2,
        "N3": p[11] * s3,
    }


def mass_matrix(theta, pi=PI) -> np.ndarray:
    """Joint-space mass matrix M(theta) of eq. (7) for the model eq. (8)-(10): shape (..., 3, 3).

    M11 = (pi2+pi3+pi5+pi6+pi7+pi8+pi9) + (pi5-pi6+pi8) cos 2t2 + (pi2-pi3-pi9) cos 2t3 + 2 pi10 cos t2 sin t3,
    M22 = pi4 + 2 pi8, M33 = pi1 + 2 pi9, M23 = M32 = -pi10 sin(t2 - t3), M12 = M13 = 0.
    Only pi1..pi12 enter.
    """
    (theta,) = _states(theta=theta)
    m = _mcn_terms(theta, _pi(pi))
    M = np.zeros(theta.shape[:-1] + (3, 3))
    M[..., 0, 0], M[..., 1, 1], M[..., 2, 2] = m["M11"], m["M22"], m["M33"]
    M[..., 1, 2] = M[..., 2, 1] = m["M23"]
    return M


def coriolis_matrix(theta, dtheta, pi=PI) -> np.ndarray:
    """Coriolis/centrifugal matrix C(theta, dtheta) of eq. (7): shape (..., 3, 3).

    From the Christoffel symbols of the first kind of M, C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j
    - dM_ij/dq_k) dq_i, so that Mdot - 2C is skew-symmetric. With a2, a3 = dM11/dt2, dM11/dt3 and
    b = pi10 cos(t2 - t3): C = [[(a2 dq2 + a3 dq3)/2, a2 dq1/2, a3 dq1/2], [-a2 dq1/2, 0, b dq3],
    [-a3 dq1/2, -b dq2, 0]].
    """
    theta, dtheta = _states(theta=theta, dtheta=dtheta)
    m = _mcn_terms(theta, _pi(pi))
    dq1, dq2, dq3 = dtheta[..., 0], dtheta[..., 1], dtheta[..., 2]
    C = np.zeros(theta.shape[:-1] + (3, 3))
    C[..., 0, 0] = 0.5 * (m["a2"] * dq2 + m["a3"] * dq3)
    C[..., 0, 1] = 0.5 * m["a2"] * dq1
    C[..., 0, 2] = 0.5 * m["a3"] * dq1
    C[..., 1, 0] = -0.5 * m["a2"] * dq1
    C[..., 1, 2] = m["b"] * dq3
    C[..., 2, 0] = -0.5 * m["a3"] * dq1
    C[..., 2, 1] = -m["b"] * dq2
    return C


def gravity(theta, pi=PI) -> np.ndarray:
    """Gravity torque N(theta) of eq. (7): (0, pi11 cos t2, pi12 sin t3), shape (..., 3) (columns 11, 12 of eq. 9).

    N = dV/dtheta of the potential V = pi11 sin t2 - pi12 cos t3 (gravity along -y of {s}, g in pi11, pi12).
    """
    (theta,) = _states(theta=theta)
    m = _mcn_terms(theta, _pi(pi))
    return np.stack([np.zeros_like(m["N2"]), m["N2"], m["N3"]], axis=-1)


def inverse_dynamics(theta, dtheta, ddtheta, pi=PI) -> np.ndarray:
    """Joint torques tau = Y(theta, dtheta, ddtheta) pi, eq. (15) (dynamics eq. 8-10 plus friction eq. 11-14).

    Evaluated without forming Y, as M ddtheta + C dtheta + N (eq. 7) + pi_fc sgn(dtheta) + pi_fv dtheta
    (eq. 11); equal to ``regressor(...) @ pi`` to rounding (tested). Includes errata E3-E5. Shape (..., 3).
    """
    theta, dtheta, ddtheta = _states(theta=theta, dtheta=dtheta, ddtheta=ddtheta)
    p = _pi(pi)
    m = _mcn_terms(theta, p)
    dq1, dq2, dq3 = dtheta[..., 0], dtheta[..., 1], dtheta[..., 2]
    ddq1, ddq2, ddq3 = ddtheta[..., 0], ddtheta[..., 1], ddtheta[..., 2]
    tau = np.empty(theta.shape)
    tau[..., 0] = m["M11"] * ddq1 + dq1 * (m["a2"] * dq2 + m["a3"] * dq3)
    tau[..., 1] = m["M22"] * ddq2 + m["M23"] * ddq3 - 0.5 * m["a2"] * dq1**2 + m["b"] * dq3**2 + m["N2"]
    tau[..., 2] = m["M23"] * ddq2 + m["M33"] * ddq3 - 0.5 * m["a3"] * dq1**2 - m["b"] * dq2**2 + m["N3"]
    tau += friction_torque(dtheta, *friction_parameters(p), 1.0, 1)  # eq. (11), phantom_pin.friction
    return tau


# --- inverse kinematics -----------------------------------------------------------------------------------------


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.mod(a + np.pi, 2.0 * np.pi) - np.pi


def inverse_kinematics(p, l1=None, l2=None, *, lengths=None, theta_limits=None, parallelogram_limits=None,
                       tol: float = 1e-10) -> np.ndarray:
    """Joint angles theta (..., 3) placing the tool point at ``p`` (..., 3) in {s}: eq. (4) inverted in closed form.

    With O = (0, l2, -l1) the shoulder, theta1 = atan2(x, z + l1) and the radius r = +-|(x, z + l1)|; in the
    arm's plane the point (r, h = y - l2) is reached by a two-link arm with absolute link angles theta2 and
    theta3 - pi/2, i.e. cos(gamma) = (r^2 + h^2 - l1^2 - l2^2) / (2 l1 l2) with gamma = theta3 - theta2 - pi/2.
    Of the (up to) four branches (r >= 0 or r < 0, gamma <= 0 or gamma > 0) the first that lies within
    ``theta_limits`` (3, 2) and ``parallelogram_limits`` (2,) on theta2 - theta3 (both radians, default
    the data file's, load_device_data().theta_limits / .parallelogram_limits) is returned, in that order;
    inside the parallelogram limits gamma is always negative, so the solution is unique there. Limits are
    inclusive to ``tol`` [rad]. On the turret axis (x = z + l1 = 0) theta1 = 0 is returned.

    Raises ValueError naming the first offending point: unreachable (|p - O| outside the annulus
    [|l1 - l2|, l1 + l2]), or reachable by the link lengths but with no branch within the limits
    (:class:`phantom_description.errors.JointLimitError`, a ValueError).
    """
    (p,) = _states(p=p)
    l1, l2 = _l12(l1, l2, lengths)
    tol = as_limit_tol(tol)
    lim = as_theta_limits(_DATA.theta_limits if theta_limits is None else theta_limits)
    plim = as_parallelogram_limits(_DATA.parallelogram_limits if parallelogram_limits is None else parallelogram_limits)
    x, y, z = p[..., 0], p[..., 1], p[..., 2] + l1
    h = y - l2
    rxy = np.hypot(x, z)
    dist = np.hypot(rxy, h)  # |p - O| without overflow (a point at 1e300 m is unreachable, not a RuntimeWarning)
    with np.errstate(over="ignore"):
        d2 = dist**2
    cg = (d2 - l1**2 - l2**2) / (2.0 * l1 * l2)
    outside = np.abs(cg) > 1.0 + 1e-12
    if np.any(outside):
        idx = np.unravel_index(np.flatnonzero(outside)[0], outside.shape)
        raise ValueError(
            f"p: {int(outside.sum())} of {outside.size} point(s) unreachable: outside the annulus "
            f"{abs(l1 - l2):.6g} m <= |p - O| <= {l1 + l2:.6g} m about the shoulder O = (0, l2, -l1); first at "
            f"index {tuple(int(i) for i in idx)}: p = {p[idx].tolist()}, |p - O| = {dist[idx]:.6g} m")
    gamma_abs = np.arccos(np.clip(cg, -1.0, 1.0))
    t1a = np.arctan2(x, z)
    found = np.zeros(x.shape, dtype=bool)
    theta = np.zeros(p.shape)
    for sign_r in (1.0, -1.0):
        t1 = t1a if sign_r > 0 else _wrap(t1a + np.pi)
        r = sign_r * rxy
        for sign_g in (-1.0, 1.0):
            g = sign_g * gamma_abs
            t2 = _wrap(np.arctan2(h, r) - np.arctan2(l2 * np.sin(g), l1 + l2 * np.cos(g)))
            t3 = t2 + g + 0.5 * np.pi
            cand = np.stack([t1, t2, t3], axis=-1)
            ok = within_limits(cand, lim, plim, tol)
            take = ok & ~found
            theta[take] = cand[take]
            found |= ok
    if not np.all(found):
        bad = ~found
        idx = np.unravel_index(np.flatnonzero(bad)[0], bad.shape)
        raise JointLimitError(
            f"p: {int(bad.sum())} of {bad.size} point(s) within the arm's reach but with no inverse-kinematics "
            f"branch inside the joint limits (theta limits {np.degrees(lim).round(3).tolist()} deg, "
            f"theta2 - theta3 in {np.degrees(plim).round(3).tolist()} deg); first at index "
            f"{tuple(int(i) for i in idx)}: p = {p[idx].tolist()}")
    return theta

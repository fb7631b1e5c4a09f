"""Compiled loops of :mod:`phantom_pin.fast.kernels` (numba; imported only by it, on first use).

Each loop is the closed form of :mod:`phantom_pin.closed_form` (eq. 7-16, errata E3-E5) for N states,
written per state with two sin/cos pairs (theta2, theta3) and the double-angle and difference identities
(cos 2t = c^2 - s^2, sin 2t = 2 s c, sin(t2 - t3) = s2 c3 - c2 s3, cos(t2 - t3) = c2 c3 + s2 s3).
The dynamics take the 14 base parameters beta (phantom_pin.base_parameters.BASE_NAMES order) of the model
they serve. M11, M23, dM11/dtheta and b = -dM23/dtheta2 are written once (:func:`_m11` ...), the friction law once
(:func:`_friction`, the compiled copy of phantom_pin.friction.friction_torque, held to it by tests/test_kernels.py).
In the same pass every loop counts its states with a value beyond ``bounds`` (|theta|, |dtheta|, |ddtheta|;
NaN and inf included), the states outside the limits ``lim`` (theta1..3 and theta2 - theta3 as [lo, hi] pairs,
then the tolerance: 9 values, inclusive to it; +-inf for none) and the speeds above ``wmax`` (friction's
dissipative range; inf for none); the caller turns the counts into the project's errors and warnings. The loops are branch-free (sin/cos by polynomial, selects for signs and checks) so that LLVM
vectorises them; they release the GIL, and phantom_pin.fast.kernels runs chunks of the states in threads.
Compiled on first use and cached on disk (:data:`CACHE` says where, or why not). Not public API.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["CACHE", "KERNELS", "ONE", "SINCOS_MAX"]

#: Where the compiled code is cached: numba's cache directory ('__pycache__' beside this file, or the
#: user-wide one when the install is read-only, or NUMBA_CACHE_DIR), or why nothing is cached.
CACHE = "numba cache (NUMBA_CACHE_DIR or beside the package or the user cache directory)"


def _jit(fn, **options):
    """numba.njit with the on-disk cache, or without it when no cache directory is writable."""
    global CACHE
    try:
        return numba.njit(cache=True, **options)(fn)
    except RuntimeError as e:  # numba found no writable cache location: compile in every process
        CACHE = f"not cached ({e}); set NUMBA_CACHE_DIR to a writable directory to cache"
        return numba.njit(cache=False, **options)(fn)


# sin and cos of one angle together, branch-free so that the loops vectorise (libm calls would not):
# Cody-Waite reduction by pi/2 in three parts (fdlibm's 33-bit split: exact products for |n| < 2^20) and
# fdlibm's minimax polynomials on [-pi/4, pi/4] (__kernel_sin, __kernel_cos). Within 2 ulp of libm for
# |x| <= SINCOS_MAX (tests/test_kernels.py); beyond it the loops count the state and redo it with libm.
_S = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
      2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
_C = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
      -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)
_PIO2 = (1.57079632673412561417e+00, 6.07710050630396597660e-11, 2.02226624871116645580e-21)
_INV_PIO2 = 6.36619772367581382433e-01
#: |angle| [rad] up to which the polynomial sin/cos is used.
SINCOS_MAX = 1e5


def sincos(x: float) -> tuple[float, float]:
    """(sin x, cos x) for |x| <= SINCOS_MAX [rad] (garbage, but no exception, beyond)."""
    s1, s2, s3, s4, s5, s6 = _S
    c1, c2, c3, c4, c5, c6 = _C
    n = math.floor(x * _INV_PIO2 + 0.5)  # x = n pi/2 + r, |r| <= pi/4
    r = ((x - n * _PIO2[0]) - n * _PIO2[1]) - n * _PIO2[2]
    z = r * r
    s = r + r * z * (s1 + z * (s2 + z * (s3 + z * (s4 + z * (s5 + z * s6)))))
    c = 1.0 - 0.5 * z + z * z * (c1 + z * (c2 + z * (c3 + z * (c4 + z * (c5 + z * c6)))))
    h = 0.5 * n
    odd = h != math.floor(h)  # n mod 4 = 0: (s, c), 1: (c, -s), 2: (-s, -c), 3: (-c, s)
    q = 0.5 * math.floor(h)
    sign = -1.0 if q != math.floor(q) else 1.0
    return sign * (c if odd else s), sign * (-s if odd else c)


def _libm_sincos(x: float) -> tuple[float, float]:
    return math.sin(x), math.cos(x)


def _sgn(x: float) -> float:
    """numpy's sign, sgn(0) = 0 (closed_form.regressor_friction, eq. 13), without a branch."""
    return (1.0 if x > 0.0 else 0.0) - (1.0 if x < 0.0 else 0.0)


def _in_box(t1, t2, t3, lim) -> bool:
    """theta inside [lo, hi] of theta1..3 and theta2 - theta3, inclusive to the tolerance: lim = (8 bounds, tol)
    (phantom_description.limits.within_limits: lo - tol <= x <= hi + tol)."""
    tol = lim[8]
    d = t2 - t3
    return ((lim[0] - tol <= t1) & (t1 <= lim[1] + tol) & (lim[2] - tol <= t2) & (t2 <= lim[3] + tol)
            & (lim[4] - tol <= t3) & (t3 <= lim[5] + tol) & (lim[6] - tol <= d) & (d <= lim[7] + tol))


def _bounded3(x1, x2, x3, bound) -> bool:
    """|x_i| <= bound for all three (False for NaN and inf)."""
    return (abs(x1) <= bound) & (abs(x2) <= bound) & (abs(x3) <= bound)


def _small(t2, t3) -> bool:
    return (abs(t2) <= SINCOS_MAX) & (abs(t3) <= SINCOS_MAX)


# --- the closed form's coefficients of eq. (7), written once (phantom_pin.closed_form._mcn_terms) -----------------


def _m11(p, s2, c2, s3, c3):
    """M11 = beta_A + beta_B2 cos 2t2 + beta_B3 cos 2t3 + 2 pi10 cos t2 sin t3 (p: the 14 base parameters)."""
    return p[0] + p[2] * (c2 * c2 - s2 * s2) + p[1] * (c3 * c3 - s3 * s3) + 2.0 * p[5] * c2 * s3


def _m23(p, s2, c2, s3, c3):
    """M23 = M32 = -pi10 sin(t2 - t3)."""
    return -p[5] * (s2 * c3 - c2 * s3)


def _dm11(p, s2, c2, s3, c3):
    """(dM11/dt2, dM11/dt3)."""
    return -4.0 * p[2] * s2 * c2 - 2.0 * p[5] * s2 * s3, -4.0 * p[1] * s3 * c3 + 2.0 * p[5] * c2 * c3


def _b(p, s2, c2, s3, c3):
    """b = pi10 cos(t2 - t3) = -dM23/dt2 = dM23/dt3."""
    return p[5] * (c2 * c3 + s2 * s3)


def _friction_sgn(v, fc, fv):
    """Eq. (11) of one joint: fc sgn(v) + fv v, branch-free (the loops vectorise with it)."""
    return fc * _sgn(v) + fv * v


def _friction(v, fc, fv, vs, mode):
    """The friction law of one joint, eq. (11)-(12): fc sgn(v) + fv v (mode 1), fc tanh(v / vs) + fv v (mode 2), 0
    (mode 0). The compiled copy of phantom_pin.friction.friction_torque (tests/test_kernels.py: within 1e-15)."""
    if mode == 1:
        return _friction_sgn(v, fc, fv)
    if mode == 2:
        return fc * math.tanh(v / vs) + fv * v
    return 0.0


# --- inverse dynamics, eq. (7) + (11): tau = M ddtheta + C dtheta + N + tau_f ------------------------------------


def _id_state(th, dq, ddq, p, j, s2, c2, s3, c3, sgn, out):
    """One state at flat offset j: M ddtheta + C dtheta + N, plus ``sgn`` (1.0 or 0.0) times eq. (11)'s friction.

    A factor, not a branch, so that the loops vectorise (the smooth law's tanh does not: it is added apart)."""
    v1, v2, v3 = dq[j], dq[j + 1], dq[j + 2]
    a1, a2, a3 = ddq[j], ddq[j + 1], ddq[j + 2]
    m11 = _m11(p, s2, c2, s3, c3)
    m23 = _m23(p, s2, c2, s3, c3)
    da2, da3 = _dm11(p, s2, c2, s3, c3)
    b = _b(p, s2, c2, s3, c3)
    out[j] = m11 * a1 + v1 * (da2 * v2 + da3 * v3) + sgn * _friction_sgn(v1, p[8], p[11])
    out[j + 1] = (p[3] * a2 + m23 * a3 - 0.5 * da2 * v1 * v1 + b * v3 * v3 + p[6] * c2
                  + sgn * _friction_sgn(v2, p[9], p[12]))
    out[j + 2] = (m23 * a2 + p[4] * a3 - 0.5 * da3 * v1 * v1 - b * v2 * v2 + p[7] * s3
                  + sgn * _friction_sgn(v3, p[10], p[13]))


def _inverse_dynamics(th, dq, ddq, p, bounds, lim, mode, vs, wmax, out):
    """Flat (3N,) arrays; mode 0 no friction, 1 eq. (11), 2 smooth. Returns (bad values, outside, too fast).

    The smooth law's tanh does not vectorise: it is added in a pass of its own after the vectorised loop."""
    n = th.shape[0] // 3
    sgn = 1.0 if mode == 1 else 0.0  # eq. (11) inside the vectorised loop
    bad = 0
    outside = 0
    fast = 0
    big = 0
    for i in range(n):
        j = 3 * i
        t1, t2, t3 = th[j], th[j + 1], th[j + 2]
        v1, v2, v3 = dq[j], dq[j + 1], dq[j + 2]
        bad += not (_bounded3(t1, t2, t3, bounds[0]) & _bounded3(v1, v2, v3, bounds[1])
                    & _bounded3(ddq[j], ddq[j + 1], ddq[j + 2], bounds[2]))
        outside += not _in_box(t1, t2, t3, lim)
        fast += not ((abs(v1) <= wmax[0]) & (abs(v2) <= wmax[1]) & (abs(v3) <= wmax[2]))
        big += not _small(t2, t3)
        s2, c2 = sincos(t2)
        s3, c3 = sincos(t3)
        _id_state(th, dq, ddq, p, j, s2, c2, s3, c3, sgn, out)
    if big:
        for i in range(n):
            j = 3 * i
            if not _small(th[j + 1], th[j + 2]):
                s2, c2 = _libm_sincos(th[j + 1])
                s3, c3 = _libm_sincos(th[j + 2])
                _id_state(th, dq, ddq, p, j, s2, c2, s3, c3, sgn, out)
    if mode == 2:
        for i in range(n):
            j = 3 * i
            out[j] += _friction(dq[j], p[8], p[11], vs, 2)
            out[j + 1] += _friction(dq[j + 1], p[9], p[12], vs, 2)
            out[j + 2] += _friction(dq[j + 2], p[10], p[13], vs, 2)
    return bad, outside, fast


# --- mass matrix and gravity, eq. (7) ---------------------------------------------------------------------------


def _mm_state(p, k, s2, c2, s3, c3, out):
    m23 = _m23(p, s2, c2, s3, c3)
    out[k] = _m11(p, s2, c2, s3, c3)
    out[k + 1] = 0.0
    out[k + 2] = 0.0
    out[k + 3] = 0.0
    out[k + 4] = p[3]
    out[k + 5] = m23
    out[k + 6] = 0.0
    out[k + 7] = m23
    out[k + 8] = p[4]


def _mass_matrix(th, p, bounds, lim, out, m11, m23):
    """Flat theta (3N,), out (9N,) row-major 3x3 per state; m11, m23: scratch (N,). Returns (bad values, outside).

    Two passes: M11 and M23 into the scratch (this loop vectorises; passed in, not allocated here, or it does
    not), then the 9 stores per state (which do not: 22 against 27 ns per state measured in one loop)."""
    n = th.shape[0] // 3
    bad = 0
    outside = 0
    big = 0
    D2, D3 = p[3], p[4]
    for i in range(n):
        t1, t2, t3 = th[3 * i], th[3 * i + 1], th[3 * i + 2]
        bad += not _bounded3(t1, t2, t3, bounds[0])
        outside += not _in_box(t1, t2, t3, lim)
        big += not _small(t2, t3)
        s2, c2 = sincos(t2)
        s3, c3 = sincos(t3)
        m11[i] = _m11(p, s2, c2, s3, c3)
        m23[i] = _m23(p, s2, c2, s3, c3)
    for i in range(n):
        k = 9 * i
        out[k] = m11[i]
        out[k + 1] = 0.0
        out[k + 2] = 0.0
        out[k + 3] = 0.0
        out[k + 4] = D2
        out[k + 5] = m23[i]
        out[k + 6] = 0.0
        out[k + 7] = m23[i]
        out[k + 8] = D3
    if big:
        for i in range(n):
            if not _small(th[3 * i + 1], th[3 * i + 2]):
                s2, c2 = _libm_sincos(th[3 * i + 1])
                s3, c3 = _libm_sincos(th[3 * i + 2])
                _mm_state(p, 9 * i, s2, c2, s3, c3, out)
    return bad, outside


def _gravity(th, p, bounds, lim, out):
    """Flat theta and out (3N,): N = (0, pi11 cos t2, pi12 sin t3). Returns (bad values, outside)."""
    n = th.shape[0] // 3
    bad = 0
    outside = 0
    big = 0
    for i in range(n):
        t1, t2, t3 = th[3 * i], th[3 * i + 1], th[3 * i + 2]
        bad += not _bounded3(t1, t2, t3, bounds[0])
        outside += not _in_box(t1, t2, t3, lim)
        big += not _small(t2, t3)
        out[3 * i] = 0.0
        out[3 * i + 1] = p[6] * sincos(t2)[1]
        out[3 * i + 2] = p[7] * sincos(t3)[0]
    if big:
        for i in range(n):
            if not _small(th[3 * i + 1], th[3 * i + 2]):
                out[3 * i + 1] = p[6] * math.cos(th[3 * i + 1])
                out[3 * i + 2] = p[7] * math.sin(th[3 * i + 2])
    return bad, outside


# --- the regressor, eq. (9a)-(9c) corrected (E3-E5), (13), (16) ----------------------------------------------


def _reg_state(dq, ddq, j, s2, c2, s3, c3, out):
    """The non-zero entries of Y (3, 18) of the state at flat offset j (inputs), at 18 j (= 54 i) of out; the
    zeros are written by the caller (a block at a time: 26 stores per state instead of 54)."""
    v1, v2, v3 = dq[j], dq[j + 1], dq[j + 2]
    a1, a2, a3 = ddq[j], ddq[j + 1], ddq[j + 2]
    S2, C2 = 2.0 * s2 * c2, c2 * c2 - s2 * s2
    S3, C3 = 2.0 * s3 * c3, c3 * c3 - s3 * s3
    s23, c23 = s2 * c3 - c2 * s3, c2 * c3 + s2 * s3
    v11 = v1 * v1
    y12 = (1.0 + C3) * a1 - 2.0 * S3 * v1 * v3
    y13 = (1.0 - C3) * a1 + 2.0 * S3 * v1 * v3
    y15 = (1.0 + C2) * a1 - 2.0 * S2 * v1 * v2
    y16 = (1.0 - C2) * a1 + 2.0 * S2 * v1 * v2
    k = 18 * j
    out[k + 1] = y12
    out[k + 2] = y13
    out[k + 4] = y15
    out[k + 5] = y16
    out[k + 6] = a1
    out[k + 7] = y15
    out[k + 8] = y13
    out[k + 9] = 2.0 * c2 * s3 * a1 - 2.0 * s2 * s3 * v1 * v2 + 2.0 * c2 * c3 * v1 * v3
    out[k + 12] = _sgn(v1)
    out[k + 15] = v1
    k += 18
    out[k + 3] = a2
    out[k + 4] = S2 * v11
    out[k + 5] = -S2 * v11
    out[k + 7] = 2.0 * a2 + S2 * v11
    out[k + 9] = -s23 * a3 + s2 * s3 * v11 + c23 * v3 * v3
    out[k + 10] = c2
    out[k + 13] = _sgn(v2)
    out[k + 16] = v2
    k += 18
    out[k + 0] = a3
    out[k + 1] = S3 * v11
    out[k + 2] = -S3 * v11
    out[k + 8] = 2.0 * a3 - S3 * v11
    out[k + 9] = -s23 * a2 - c2 * c3 * v11 - c23 * v2 * v2
    out[k + 11] = s3
    out[k + 14] = _sgn(v3)
    out[k + 17] = v3




_REG_BLOCK = 512  # states per block of the regressor (54 doubles each: 221 kB, inside L2)


def _regressor(th, dq, ddq, bounds, out):
    """Flat (3N,) inputs, out (54N,) = (N, 3, 18) row-major. Returns the count of states with bad values."""
    n = th.shape[0] // 3
    bad = 0
    big = 0
    for start in range(0, n, _REG_BLOCK):
        stop = min(start + _REG_BLOCK, n)
        out[54 * start:54 * stop] = 0.0  # the zeros of a block that stays in cache, then the non-zero entries
        for i in range(start, stop):
            j = 3 * i
            t2, t3 = th[j + 1], th[j + 2]
            bad += not (_bounded3(th[j], t2, t3, bounds[0]) & _bounded3(dq[j], dq[j + 1], dq[j + 2], bounds[1])
                        & _bounded3(ddq[j], ddq[j + 1], ddq[j + 2], bounds[2]))
            big += not _small(t2, t3)
            s2, c2 = sincos(t2)
            s3, c3 = sincos(t3)
            _reg_state(dq, ddq, j, s2, c2, s3, c3, out)
    if big:
        for i in range(n):
            j = 3 * i
            if not _small(th[j + 1], th[j + 2]):
                s2, c2 = _libm_sincos(th[j + 1])
                s3, c3 = _libm_sincos(th[j + 2])
                _reg_state(dq, ddq, j, s2, c2, s3, c3, out)
    return bad


for _name in ("sincos", "_libm_sincos", "_sgn", "_in_box", "_bounded3", "_small", "_m11", "_m23", "_dm11", "_b",
              "_friction_sgn", "_friction", "_id_state", "_mm_state", "_reg_state"):
    globals()[_name] = _jit(globals()[_name], inline="always")


# --- one state per call (both faces of a model, phantom_pin.fast.faces): out preallocated by the caller ------------
# Few arguments (each array argument costs numba's dispatcher ~0.1 us): every constant of the model is in one vector
# c, laid out as phantom_pin.fast.backend.LAYOUT (the literal offsets below; tests/test_kernels.py checks each):
#   c[0:8] joint limits (theta1..3, theta2 - theta3: [lo, hi]), c[8] their tolerance, c[9:13] value bounds
#   (|theta|, |dtheta|, |ddtheta|, |tau|), c[13:15] lengths (l1, l2), c[15:29] beta, c[29:32] and c[32:35] friction's
#   dissipative speeds (eq. 11, smooth), c[35] the smooth law's velocity scale.
# Status bits returned: 1 a value beyond its bound (NaN, inf included), 2 theta outside the limits, 4 a speed above
# friction's dissipative range; the unchecked face ignores them. Same formulas and sin/cos as the loops above: a
# state gives the same bits one at a time as in a batch. The friction mode is a compile-time constant: inverse and
# forward dynamics are three functions each (ONE[...][mode]).


def _sc(t: float) -> tuple[float, float]:
    if abs(t) <= SINCOS_MAX:
        return sincos(t)
    return math.sin(t), math.cos(t)


def _status_theta(th, c) -> int:
    st = 0 if _bounded3(th[0], th[1], th[2], c[9]) else 1
    if not _in_box(th[0], th[1], th[2], c[0:9]):
        st |= 2
    return st


def _speeds(dq, c, mode) -> int:
    if mode == 0:
        return 0
    k = 29 if mode == 1 else 32
    return 0 if (abs(dq[0]) <= c[k]) & (abs(dq[1]) <= c[k + 1]) & (abs(dq[2]) <= c[k + 2]) else 4


def one_forward_kinematics(th, c, out):
    """Pose of {t} in {s}, eq. (2)-(4), with the lengths (l1, l2) = c[13:15]: out (4, 4)."""
    l1, l2 = c[13], c[14]
    s1, c1 = _sc(th[0])
    s2, c2 = _sc(th[1])
    s3, c3 = _sc(th[2])
    r = l1 * c2 + l2 * s3
    out[0, 0] = c1
    out[0, 1] = -s1 * s3
    out[0, 2] = s1 * c3
    out[0, 3] = s1 * r
    out[1, 0] = 0.0
    out[1, 1] = c3
    out[1, 2] = s3
    out[1, 3] = l2 + l1 * s2 - l2 * c3
    out[2, 0] = -s1
    out[2, 1] = -c1 * s3
    out[2, 2] = c1 * c3
    out[2, 3] = -l1 + c1 * r
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0
    return _status_theta(th, c)


def one_spatial_jacobian(th, c, out):
    """J^s of eq. (5), rows (v; w): out (6, 3)."""
    l1, l2 = c[13], c[14]
    s1, c1 = _sc(th[0])
    s2, c2 = _sc(th[1])
    for i in range(6):
        for j in range(3):
            out[i, j] = 0.0
    out[0, 0] = l1
    out[4, 0] = 1.0
    out[0, 1] = -l1 * s1 * s2
    out[1, 1] = l1 * c2
    out[2, 1] = -l1 * c1 * s2
    out[0, 2] = s1 * (l2 + l1 * s2)
    out[1, 2] = l1 * (c1 - c2)
    out[2, 2] = c1 * (l2 + l1 * s2)
    out[3, 2] = -c1
    out[5, 2] = s1
    return _status_theta(th, c)


def one_body_jacobian(th, c, out):
    """J^b of eq. (6) as recovered (errata E2), rows (v; w): out (6, 3)."""
    l1, l2 = c[13], c[14]
    s2, c2 = _sc(th[1])
    s3, c3 = _sc(th[2])
    for i in range(6):
        for j in range(3):
            out[i, j] = 0.0
    out[0, 0] = l1 * c2 + l2 * s3
    out[1, 1] = l1 * (c2 * c3 + s2 * s3)
    out[2, 1] = -l1 * (s2 * c3 - c2 * s3)
    out[2, 2] = l2
    out[3, 2] = -1.0
    out[4, 0] = c3
    out[5, 0] = s3
    return _status_theta(th, c)


def one_mass_matrix(th, c, out):
    s2, c2 = _sc(th[1])
    s3, c3 = _sc(th[2])
    _mm_state(c[15:29], 0, s2, c2, s3, c3, out.reshape(9))
    return _status_theta(th, c)


def one_gravity(th, c, out):
    out[0] = 0.0
    out[1] = c[21] * _sc(th[1])[1]
    out[2] = c[22] * _sc(th[2])[0]
    return _status_theta(th, c)


def _one_tau(th, dq, ddq, c, out, mode):
    s2, c2 = _sc(th[1])
    s3, c3 = _sc(th[2])
    p = c[15:29]
    _id_state(th, dq, ddq, p, 0, s2, c2, s3, c3, 1.0 if mode == 1 else 0.0, out)
    if mode == 2:
        for i in range(3):
            out[i] += _friction(dq[i], p[8 + i], p[11 + i], c[35], 2)


def _one_inverse_dynamics(th, dq, ddq, c, out, mode):
    _one_tau(th, dq, ddq, c, out, mode)
    st = _status_theta(th, c) | _speeds(dq, c, mode)
    if not (_bounded3(dq[0], dq[1], dq[2], c[10]) & _bounded3(ddq[0], ddq[1], ddq[2], c[11])):
        st |= 1
    return st


def _one_forward_dynamics(th, dq, tau, c, out, mode):
    """ddtheta = M^-1 (tau - h - tau_f), with the status bits of the module's one-state functions."""
    _forward_dynamics_into(th, dq, tau, c, out, mode, np.zeros(3))
    st = _status_theta(th, c) | _speeds(dq, c, mode)
    if not (_bounded3(dq[0], dq[1], dq[2], c[10]) & _bounded3(tau[0], tau[1], tau[2], c[12])):
        st |= 1
    return st


def _forward_dynamics_into(th, dq, tau, c, out, mode, zero):
    """ddtheta = M^-1 (tau - h - tau_f) into out; ``zero`` a (3,) array of zeros (the plant passes its own: no
    allocation per call)."""
    s2, c2 = _sc(th[1])
    s3, c3 = _sc(th[2])
    _forward_dynamics_sc(dq, tau, c[15:29], c[35], out, mode, zero, s2, c2, s3, c3)


def _forward_dynamics_sc(dq, tau, p, vs, out, mode, zero, s2, c2, s3, c3):
    """The same with the base parameters p (14,), the smooth law's velocity scale vs and sin and cos of theta2,
    theta3 given: M = [[m11, 0, 0], [0, D2, m23], [0, m23, D3]] solved by blocks."""
    _id_state(dq, dq, zero, p, 0, s2, c2, s3, c3, 1.0 if mode == 1 else 0.0, out)  # h + tau_f (_one_tau)
    if mode == 2:
        for i in range(3):
            out[i] += _friction(dq[i], p[8 + i], p[11 + i], vs, 2)
    r1, r2, r3 = tau[0] - out[0], tau[1] - out[1], tau[2] - out[2]
    D2, D3 = p[3], p[4]
    m11 = _m11(p, s2, c2, s3, c3)
    m23 = _m23(p, s2, c2, s3, c3)
    det = D2 * D3 - m23 * m23
    out[0] = r1 / m11
    out[1] = (D3 * r2 - m23 * r3) / det
    out[2] = (D2 * r3 - m23 * r2) / det


def one_inverse_dynamics_none(th, dq, ddq, c, out):
    """tau = M ddtheta + C dtheta + N, eq. (7): out (3,)."""
    return _one_inverse_dynamics(th, dq, ddq, c, out, 0)


def one_inverse_dynamics_sgn(th, dq, ddq, c, out):
    """tau = M ddtheta + C dtheta + N + tau_f, eq. (7), (11): out (3,)."""
    return _one_inverse_dynamics(th, dq, ddq, c, out, 1)


def one_inverse_dynamics_smooth(th, dq, ddq, c, out):
    """The same with the smooth friction law (tanh)."""
    return _one_inverse_dynamics(th, dq, ddq, c, out, 2)


def one_forward_dynamics_none(th, dq, tau, c, out):
    """ddtheta = M^-1 (tau - C dtheta - N), eq. (7): out (3,)."""
    return _one_forward_dynamics(th, dq, tau, c, out, 0)


def one_forward_dynamics_sgn(th, dq, tau, c, out):
    """ddtheta = M^-1 (tau - C dtheta - N - tau_f), eq. (7), (11): out (3,)."""
    return _one_forward_dynamics(th, dq, tau, c, out, 1)


def one_forward_dynamics_smooth(th, dq, tau, c, out):
    """The same with the smooth friction law (tanh)."""
    return _one_forward_dynamics(th, dq, tau, c, out, 2)


def one_coriolis_matrix(th, dq, c, out):
    """Christoffel C of eq. (7) (closed_form.coriolis_matrix): out (3, 3)."""
    s2, c2 = _sc(th[1])
    s3, c3 = _sc(th[2])
    p = c[15:29]
    da2, da3 = _dm11(p, s2, c2, s3, c3)
    b = _b(p, s2, c2, s3, c3)
    v1, v2, v3 = dq[0], dq[1], dq[2]
    out[0, 0] = 0.5 * (da2 * v2 + da3 * v3)
    out[0, 1] = 0.5 * da2 * v1
    out[0, 2] = 0.5 * da3 * v1
    out[1, 0] = -0.5 * da2 * v1
    out[1, 1] = 0.0
    out[1, 2] = b * v3
    out[2, 0] = -0.5 * da3 * v1
    out[2, 1] = -b * v2
    out[2, 2] = 0.0
    st = _status_theta(th, c)
    if not _bounded3(v1, v2, v3, c[10]):
        st |= 1
    return st


for _name in ("_sc", "_status_theta", "_speeds", "_one_tau", "_one_inverse_dynamics", "_forward_dynamics_sc",
              "_forward_dynamics_into", "_one_forward_dynamics"):
    globals()[_name] = _jit(globals()[_name], inline="always")

#: name -> compiled one-state function; "inverse_dynamics" and "forward_dynamics" -> (no friction, eq. 11, smooth),
#: indexed by phantom_pin.friction.friction_mode (phantom_pin.fast.faces).
ONE = {name[4:]: _jit(globals()[name]) for name in (
    "one_forward_kinematics", "one_spatial_jacobian", "one_body_jacobian", "one_mass_matrix", "one_gravity",
    "one_coriolis_matrix")}
ONE["inverse_dynamics"] = tuple(_jit(globals()[f"one_inverse_dynamics_{m}"]) for m in ("none", "sgn", "smooth"))
ONE["forward_dynamics"] = tuple(_jit(globals()[f"one_forward_dynamics_{m}"]) for m in ("none", "sgn", "smooth"))


#: name -> compiled loop (nogil: phantom_pin.fast.kernels runs chunks of the states in threads).
KERNELS = {name: _jit(fn, nogil=True) for name, fn in (
    ("inverse_dynamics", _inverse_dynamics), ("mass_matrix", _mass_matrix), ("gravity", _gravity),
    ("regressor", _regressor))}


# --- the compiled plant: phantom_pin.simulation.simulate's plant and its built-in controllers, one loop per run ------
# phantom_pin.fast.plant packs a run (or a batch of runs, one row per case) into the arrays below by these layouts
# (module constants of this file, frozen where the compiled functions read them, so that the on-disk cache, keyed on
# this file, can never pair a function with another layout) and reads the records back. The arithmetic is the Python
# path's, operation for operation, wherever that path is scalar Python or this module's own functions (the stops,
# the thermal limit, the saturation, the integrators, the encoder, forward dynamics); where it is numpy (tanh, 3 x 3
# products, dot products) results agree to rounding.

# per-case integers ci[i, :]
CI_METHOD, CI_ZOH, CI_SUBSTEPS, CI_FRICTION, CI_STICTION, CI_STOPS, CI_TOOL, CI_ENCODER, CI_BACKWARD, CI_ROTOR, \
    CI_LIMIT, CI_NODES, CI_FULL, CI_TOOL_POINT, CI_SIZE = range(15)
# per-case floats cf[i, :]: the plant's constant vector (phantom_pin.fast.backend.LAYOUT) first, then
CF_STOPS, CF_TOOL, CF_ROTOR, CF_QUANTUM, CF_STICTION, CF_LIMIT = 36, 39, 42, 45, 48, 59
# a saturation's limit (the plant's at CF_LIMIT, a MotorSaturation node's at its parameters), relative offsets
SL_KIND, SL_TORQUE, SL_THERMAL, SL_PEAK, SL_AMP, SL_STATEFUL, SL_WARN, SL_SIZE = 0, 1, 4, 16, 19, 22, 23, 24
CF_SIZE = CF_LIMIT + SL_SIZE
# a saturation's state (the plant's in ps[i, :], a node's in its state), relative offsets: the thermal network and
# limit (rises over ambient, the last sample's time, NaN for none, what it let through, the hottest winding), the
# record (phantom_pin.control.Saturation's fields, NaN for None) and the record as it was at the first clip (the
# warning's text is made of it)
SS_TW, SS_TH, SS_TLAST, SS_APPLIED, SS_HOTTEST = 0, 3, 6, 7, 10
SS_COUNT, SS_CALLS, SS_FIRST, SS_LAST, SS_FIRST_ALLOWED, SS_LOWEST, SS_PEAK, SS_ALLOWED, SS_LAST_SAT, SS_WARNED = \
    13, 16, 17, 18, 19, 22, 25, 28, 31, 34
SS_SNAP, SS_SIZE = 35, 56  # taken, calls, count, peak, lowest, first, first allowed, hottest, winding rise (3 each)
# law nodes nodes[i, q, :] = (kind, parameter offset, state offset, argument, reference offset), in post-order
NODE_KIND, NODE_PARAMS, NODE_STATE, NODE_ARG, NODE_REF, NODE_SIZE = range(6)
K_CONSTANT, K_GRAVITY, K_FRICTION, K_WALL, K_SPRING, K_COMPUTED_TORQUE, K_SUM, K_SATURATION, K_DELAY = range(1, 10)
# status of a run: 0 done, 1 diverged (at info[i, 0] [s], in the step from sample info[i, 1]), 2 not representable after all (the caller reruns it on the
# Python path: nothing has been written back), 3 the law returned a non-finite torque (info[i, 0] its time, 1:4 it)
ST_DONE, ST_DIVERGED, ST_UNSUPPORTED, ST_BAD_TORQUE = 0, 1, 2, 3


def _max0(x):
    """Python's max(0.0, x)."""
    return x if x > 0.0 else 0.0


def _dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _tool_jacobian(th, l1, l2, p, J):
    """The tool point p (3,) of eq. (4) (one_forward_kinematics' expressions) and its Jacobian J_p = dp/dtheta,
    row-major into J (9,) (phantom_pin.model's J_v - [p]x J_w, written as the derivative of eq. 4)."""
    s1, c1 = _sc(th[0])
    s2, c2 = _sc(th[1])
    s3, c3 = _sc(th[2])
    _tool_jacobian_sc(l1, l2, p, J, s1, c1, s2, c2, s3, c3)


def _tool_jacobian_sc(l1, l2, p, J, s1, c1, s2, c2, s3, c3):
    """The same from sin and cos of theta1..3."""
    r = l1 * c2 + l2 * s3
    p[0] = s1 * r
    p[1] = l2 + l1 * s2 - l2 * c3
    p[2] = -l1 + c1 * r
    J[0] = c1 * r
    J[1] = -l1 * s1 * s2
    J[2] = l2 * s1 * c3
    J[3] = 0.0
    J[4] = l1 * c2
    J[5] = l2 * s3
    J[6] = -s1 * r
    J[7] = -l1 * c1 * s2
    J[8] = l2 * c1 * c3


def _jt(J, F, out):
    """out = J^T F for J row-major (9,)."""
    for j in range(3):
        out[j] = J[j] * F[0] + J[3 + j] * F[1] + J[6 + j] * F[2]


def _jv(J, v, out):
    """out = J v for J row-major (9,)."""
    for i in range(3):
        out[i] = J[3 * i] * v[0] + J[3 * i + 1] * v[1] + J[3 * i + 2] * v[2]


def _stops(th, dq, cf, out):
    """phantom_pin.simulation.JointStops.evaluate, the same operations: tau_stop into out; (potential, dissipation).
    The limits are the plant's constant vector's (cf[0:8]), the stops' stiffness, damping and skin cf[CF_STOPS:+3]."""
    k, b, skin = cf[CF_STOPS], cf[CF_STOPS + 1], cf[CF_STOPS + 2]
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    V = 0.0
    D = 0.0
    for i in range(3):
        lo, hi = cf[2 * i], cf[2 * i + 1]
        if th[i] > hi:
            p, pd, s = th[i] - hi, dq[i], -1.0
        elif th[i] < lo:
            p, pd, s = lo - th[i], -dq[i], 1.0
        else:
            continue
        q = p / skin
        f = _max0(k * p + b * (q if q < 1.0 else 1.0) * pd)
        out[i] += s * f
        V += 0.5 * k * p * p
        D += (f - k * p) * pd
    d, dd = th[1] - th[2], dq[1] - dq[2]
    lo, hi = cf[6], cf[7]
    if d > hi or d < lo:
        if d > hi:
            p, pd, s = d - hi, dd, -1.0
        else:
            p, pd, s = lo - d, -dd, 1.0
        q = p / skin
        f = _max0(k * p + b * (q if q < 1.0 else 1.0) * pd)
        out[1] += s * f
        out[2] -= s * f
        V += 0.5 * k * p * p
        D += (f - k * p) * pd
    return V, D


# -- the thermal limit (phantom_pin.thermal.ThermalLimit: bound, advance, allowed), the same operations ------------

def _thermal_bound(sl, ss, b):
    """ThermalLimit.bound over the next sample: b (3,) [N m]. sl[SL_THERMAL:] = a00, a01, a10, a11, gw, gh, r0, r1,
    decay, the maximum rise, ambient, dt."""
    o = SL_THERMAL
    a00, a01, gw = sl[o], sl[o + 1], sl[o + 4]
    r0, r1, decay, t_max = sl[o + 6], sl[o + 7], sl[o + 8], sl[o + 9]
    for i in range(3):
        tw, th = ss[SS_TW + i], ss[SS_TH + i]
        free = a00 * tw + a01 * th
        p = (t_max - decay * (t_max - tw) - free) / gw
        if p <= 0.0:
            b[i] = 0.0
            continue
        c1, c2 = r0 + 0.5 * r1 * (tw + free), 0.5 * r1 * gw * (r0 + r1 * tw)
        i2 = 2.0 * p / (c1 + math.sqrt(c1 * c1 + 4.0 * c2 * p))
        x = math.sqrt(i2) / sl[SL_AMP + i]
        peak = sl[SL_PEAK + i]
        b[i] = x if x < peak else peak


def _thermal_advance(sl, ss):
    """ThermalLimit.advance of what the last sample let through (ss[SS_APPLIED:]) over one sample: the network's
    state (ThermalNetwork.advance)."""
    o = SL_THERMAL
    a00, a01, a10, a11, gw, gh = sl[o], sl[o + 1], sl[o + 2], sl[o + 3], sl[o + 4], sl[o + 5]
    r0, r1 = sl[o + 6], sl[o + 7]
    for j in range(3):
        i = abs(ss[SS_APPLIED + j]) * sl[SL_AMP + j]
        tw, th = ss[SS_TW + j], ss[SS_TH + j]
        free = a00 * tw + a01 * th
        i2 = i * i
        p = i2 * (r0 + 0.5 * r1 * (tw + free) + 0.5 * r1 * gw * (r0 + r1 * tw) * i2)
        ss[SS_TW + j] = free + gw * p
        ss[SS_TH + j] = a10 * tw + a11 * th + gh * p


def _thermal_allowed(t, cmd, sl, ss, b):
    """ThermalLimit.allowed: the previous sample's heat, then the bound b (3,); ST_UNSUPPORTED if the time since the
    last sample is not one sample period (the Python path integrates any interval)."""
    dt = sl[SL_THERMAL + 11]
    last = ss[SS_TLAST]
    if not math.isnan(last) and t > last:
        if not abs((t - last) - dt) <= 1e-9 * dt:
            return ST_UNSUPPORTED
        _thermal_advance(sl, ss)
    ss[SS_TLAST] = t
    _thermal_bound(sl, ss, b)
    ambient = sl[SL_THERMAL + 10]
    for i in range(3):
        x = cmd[i]
        lo = -b[i]
        x = lo if x < lo else x  # np.clip = minimum(maximum(x, lo), hi)
        ss[SS_APPLIED + i] = b[i] if x > b[i] else x
        w = ss[SS_TW + i] + ambient
        h = ss[SS_HOTTEST + i]
        ss[SS_HOTTEST + i] = w if (math.isnan(h) or w > h) else h
    return ST_DONE


def _saturate(t, cmd, sl, ss, out, mask, b):
    """phantom_pin.control.Saturation.apply, one sample: the limit asked once (constant or thermal), cmd clipped
    into out, mask (3,) bool, the record in ss (and, with sl[SL_WARN], the record as it is at the first clip).
    A non-finite command hands the run back (ST_BAD_TORQUE): the Python path's Saturation zeroes, records and warns it."""
    if not (np.isfinite(cmd[0]) and np.isfinite(cmd[1]) and np.isfinite(cmd[2])):
        return ST_BAD_TORQUE
    if sl[SL_KIND] == 2.0:
        if _thermal_allowed(t, cmd, sl, ss, b) != ST_DONE:
            return ST_UNSUPPORTED
    else:
        b[0], b[1], b[2] = sl[SL_TORQUE], sl[SL_TORQUE + 1], sl[SL_TORQUE + 2]
    any_clip = False
    stateful = sl[SL_STATEFUL] != 0.0
    for i in range(3):
        x, lim = cmd[i], b[i]
        lo = -lim
        y = lo if x < lo else x
        out[i] = lim if y > lim else y
        mask[i] = abs(x) > lim
        any_clip = any_clip or mask[i]
        if stateful:
            w = ss[SS_LOWEST + i]
            ss[SS_LOWEST + i] = lim if (math.isnan(w) or lim < w) else w  # np.minimum (allowed.copy() at first)
        a = abs(x)
        ss[SS_PEAK + i] = a if a > ss[SS_PEAK + i] else ss[SS_PEAK + i]
        ss[SS_LAST_SAT + i] = 1.0 if mask[i] else 0.0
        ss[SS_ALLOWED + i] = lim
    ss[SS_CALLS] += 1.0
    if any_clip:
        for i in range(3):
            if mask[i]:
                ss[SS_COUNT + i] += 1.0
        if math.isnan(ss[SS_FIRST]):
            ss[SS_FIRST] = t
            for i in range(3):
                ss[SS_FIRST_ALLOWED + i] = b[i]
        ss[SS_LAST] = t
        if sl[SL_WARN] != 0.0 and ss[SS_WARNED] == 0.0:  # Saturation.warn_once at the first clip: its text's record
            ss[SS_WARNED] = 1.0
            o = SS_SNAP
            ss[o] = 1.0
            ss[o + 1] = ss[SS_CALLS]
            for i in range(3):
                ss[o + 2 + i] = ss[SS_COUNT + i]
                ss[o + 5 + i] = ss[SS_PEAK + i]
                ss[o + 8 + i] = ss[SS_LOWEST + i]
                ss[o + 12 + i] = ss[SS_FIRST_ALLOWED + i]
                ss[o + 15 + i] = ss[SS_HOTTEST + i]
                ss[o + 18 + i] = ss[SS_TW + i]  # the winding's rise (the network's state)
            ss[o + 11] = ss[SS_FIRST]
    return ST_DONE


def _clip(cmd, b, out):
    """Saturation.clip: cmd clipped to the sample's allowed torque b."""
    for i in range(3):
        x, lim = cmd[i], b[i]
        lo = -lim
        y = lo if x < lo else x
        out[i] = lim if y > lim else y


# -- the built-in controllers (phantom_pin.control), one law node each ------------------------------------------

def _law(t, e, ths, dths, nd, nnodes, npar, nst, ref, stack, p, J, v, F, b, mask):
    """The controller's torque at (t, what it sees) into stack[0]: the nodes in post-order, each pushing its (3,) (a
    sum pops its terms, a saturation or a delay transforms the top). ``e``: the index of this evaluation (the row of
    a computed torque's tabulated reference); p, J (9,), v, F, b, mask: scratch. Returns a status (ST_DONE or
    ST_UNSUPPORTED)."""
    sp = 0
    have = False  # sin and cos of the angles, computed once for every node that needs them
    s1 = c1 = s2 = c2 = s3 = c3 = 0.0
    for q in range(nnodes):
        kind, po, so, arg = nd[q, 0], nd[q, 1], nd[q, 2], nd[q, 3]
        if not have and (kind == K_GRAVITY or kind == K_WALL or kind == K_SPRING or kind == K_COMPUTED_TORQUE):
            s1, c1 = _sc(ths[0])
            s2, c2 = _sc(ths[1])
            s3, c3 = _sc(ths[2])
            have = True
        if kind == K_CONSTANT:
            stack[sp, 0], stack[sp, 1], stack[sp, 2] = npar[po], npar[po + 1], npar[po + 2]
            sp += 1
        elif kind == K_GRAVITY:  # GravityCompensation: N(theta) of its model, one_gravity
            stack[sp, 0] = 0.0
            stack[sp, 1] = npar[po + 21] * c2
            stack[sp, 2] = npar[po + 22] * s3
            sp += 1
        elif kind == K_FRICTION:  # FrictionCompensation: phantom_pin.friction.friction_torque
            mode, scale, deadband = npar[po + 7], npar[po + 6], npar[po + 8]
            for i in range(3):
                w = dths[i]
                fc, fv = npar[po + i], npar[po + 3 + i]
                if mode == 2.0:
                    stack[sp, i] = fc * math.tanh(w / scale) + fv * w
                elif deadband != 0.0:
                    stack[sp, i] = fc * (_sgn(w) if abs(w) > deadband else 0.0) + fv * w
                else:
                    stack[sp, i] = fc * _sgn(w) + fv * w
            sp += 1
        elif kind == K_WALL:  # VirtualWall: F = max(0, K depth - B v_n) n inside, tau = J_p^T F
            _tool_jacobian_sc(npar[po + 13], npar[po + 14], p, J, s1, c1, s2, c2, s3, c3)
            depth = -((p[0] - npar[po + 36]) * npar[po + 39] + (p[1] - npar[po + 37]) * npar[po + 40]
                      + (p[2] - npar[po + 38]) * npar[po + 41])
            if depth <= 0.0:
                stack[sp, 0] = 0.0
                stack[sp, 1] = 0.0
                stack[sp, 2] = 0.0
            else:
                _jv(J, dths, v)
                vn = v[0] * npar[po + 39] + v[1] * npar[po + 40] + v[2] * npar[po + 41]
                f = _max0(npar[po + 42] * depth - npar[po + 43] * vn)
                F[0], F[1], F[2] = f * npar[po + 39], f * npar[po + 40], f * npar[po + 41]
                _jt(J, F, v)
                stack[sp, 0], stack[sp, 1], stack[sp, 2] = v[0], v[1], v[2]
            sp += 1
        elif kind == K_SPRING:  # Spring: F = -K P (p - anchor) - B P J_p dtheta, tau = J_p^T F
            _tool_jacobian_sc(npar[po + 13], npar[po + 14], p, J, s1, c1, s2, c2, s3, c3)
            _jv(J, dths, v)
            K, B = npar[po + 39], npar[po + 40]
            for i in range(3):
                o = po + 41 + 3 * i  # row i of P
                e_i = (npar[o] * (p[0] - npar[po + 36]) + npar[o + 1] * (p[1] - npar[po + 37])
                       + npar[o + 2] * (p[2] - npar[po + 38]))
                de_i = npar[o] * v[0] + npar[o + 1] * v[1] + npar[o + 2] * v[2]
                F[i] = -K * e_i - B * de_i
            _jt(J, F, v)
            stack[sp, 0], stack[sp, 1], stack[sp, 2] = v[0], v[1], v[2]
            sp += 1
        elif kind == K_COMPUTED_TORQUE:  # ComputedTorque: M (ddq_d + kd (dq_d - dq) + kp (q_d - q)) + C dq + N
            r = nd[q, 4] + e
            for i in range(3):
                v[i] = (ref[r, 6 + i] + npar[po + 39 + i] * (ref[r, 3 + i] - dths[i])
                        + npar[po + 36 + i] * (ref[r, i] - ths[i]))
            _id_state(ths, dths, v, npar[po + 15:po + 29], 0, s2, c2, s3, c3, 0.0, F)
            stack[sp, 0], stack[sp, 1], stack[sp, 2] = F[0], F[1], F[2]
            sp += 1
        elif kind == K_SUM:  # Sum: the terms left to right
            base = sp - arg
            for k in range(1, arg):
                stack[base, 0] = stack[base, 0] + stack[base + k, 0]
                stack[base, 1] = stack[base, 1] + stack[base + k, 1]
                stack[base, 2] = stack[base, 2] + stack[base + k, 2]
            sp = base + 1
        elif kind == K_SATURATION:  # MotorSaturation: every call a sample of its Saturation
            top = stack[sp - 1]
            F[0], F[1], F[2] = top[0], top[1], top[2]
            st = _saturate(t, F, npar[po:po + SL_SIZE], nst[so:so + SS_SIZE], top, mask, b)
            if st != ST_DONE:  # ST_UNSUPPORTED (a thermal interval) or ST_BAD_TORQUE (a non-finite command)
                return st
        elif kind == K_DELAY:  # ComputationDelay: the command of ``arg`` samples ago (sampled calls, in order)
            top = stack[sp - 1]
            k = 0 if t == 0.0 else int(nst[so])
            ring = nst[so + 4:so + 4 + 3 * (arg + 1)]
            slot = 3 * (k % (arg + 1))
            ring[slot], ring[slot + 1], ring[slot + 2] = top[0], top[1], top[2]
            if k == 0:
                nst[so + 1], nst[so + 2], nst[so + 3] = top[0], top[1], top[2]
            if k >= arg:
                old = 3 * ((k - arg) % (arg + 1))
                top[0], top[1], top[2] = ring[old], ring[old + 1], ring[old + 2]
            elif npar[po] != 0.0:
                top[0], top[1], top[2] = npar[po + 1], npar[po + 2], npar[po + 3]
            else:
                top[0], top[1], top[2] = nst[so + 1], nst[so + 2], nst[so + 3]
            nst[so] = k + 1
    return ST_DONE


# -- the plant: eq. (7) with friction (11), stops, the tool force, the rotors; one stage's derivative ----------------

def _deriv(th, dq, u, cf, p, fmode, stiction, stops, tool, rotor, zero, a, P, total, ts, tt, f, pp, J, Minv):
    """ddtheta into a and the powers (motor, tool, stops, friction, stop dissipation) into P at one stage
    (phantom_pin.simulation's deriv, the same operations); total, ts, tt, f, pp (3,), J (9,): scratch; Minv (9,):
    M^-1 with the rotors or stick-slip (for the impulse). cf's first 36 entries are the plant's constant vector, p
    a copy of its base parameters (a slice would cost a reference count per stage)."""
    s2, c2 = _sc(th[1])  # once per stage, for the tool force and the dynamics alike
    s3, c3 = _sc(th[2])
    for i in range(3):
        total[i] = u[i]
    p_tool = 0.0
    p_stop = 0.0
    d_stop = 0.0
    if stops:
        _, d_stop = _stops(th, dq, cf, ts)
        for i in range(3):
            total[i] = total[i] + ts[i]
        p_stop = _dot3(ts, dq)
    if tool:
        s1, c1 = _sc(th[0])
        _tool_jacobian_sc(cf[13], cf[14], pp, J, s1, c1, s2, c2, s3, c3)
        for j in range(3):
            tt[j] = J[j] * cf[CF_TOOL] + J[3 + j] * cf[CF_TOOL + 1] + J[6 + j] * cf[CF_TOOL + 2]
        for i in range(3):
            total[i] = total[i] + tt[i]
        p_tool = _dot3(tt, dq)
    p_f = 0.0
    if stiction or fmode != 0:
        for i in range(3):
            if stiction:  # the dry part is the step's impulse (phantom_pin.friction.Stiction)
                f[i] = cf[CF_STICTION + 6 + i] * dq[i]
            else:
                f[i] = _friction(dq[i], cf[23 + i], cf[26 + i], cf[35], fmode)
            total[i] = total[i] - f[i]
        p_f = _dot3(f, dq)
    if not rotor and not stiction:
        _forward_dynamics_sc(dq, total, p, cf[35], a, 0, zero, s2, c2, s3, c3)
    else:  # M (+ the rotors) a = total - (C dtheta + N), by blocks
        _id_state(dq, dq, zero, p, 0, s2, c2, s3, c3, 0.0, pp)  # C dtheta + N (_one_tau without friction)
        m11 = _m11(p, s2, c2, s3, c3)
        m23 = _m23(p, s2, c2, s3, c3)
        m22, m33 = p[3], p[4]
        if rotor:
            m11 = m11 + cf[CF_ROTOR]
            m22 = m22 + cf[CF_ROTOR + 1]
            m33 = m33 + cf[CF_ROTOR + 2]
        r1, r2, r3 = total[0] - pp[0], total[1] - pp[1], total[2] - pp[2]
        det = m22 * m33 - m23 * m23
        a[0] = r1 / m11
        a[1] = (m33 * r2 - m23 * r3) / det
        a[2] = (m22 * r3 - m23 * r2) / det
        Minv[0], Minv[1], Minv[2] = 1.0 / m11, 0.0, 0.0
        Minv[3], Minv[4], Minv[5] = 0.0, m33 / det, -m23 / det
        Minv[6], Minv[7], Minv[8] = 0.0, -m23 / det, m22 / det
    P[0] = _dot3(u, dq)
    P[1] = p_tool
    P[2] = p_stop
    P[3] = p_f
    P[4] = d_stop


def _impulse(W, v_free, v_prev, h, cf, v, lam):
    """phantom_pin.friction.Stiction.impulse (projected Gauss-Seidel, the same operations): lam (3,) and the
    velocity v = v_free + W lam it reaches (W = M^-1 row-major (9,))."""
    o = CF_STICTION
    stick = cf[o + 9]
    iterations = int(cf[o + 10])
    mu0 = (cf[o + 3] if abs(v_prev[0]) <= stick else cf[o]) * h
    mu1 = (cf[o + 4] if abs(v_prev[1]) <= stick else cf[o + 1]) * h
    mu2 = (cf[o + 5] if abs(v_prev[2]) <= stick else cf[o + 2]) * h
    for i in range(3):
        v[i] = v_free[i]
        lam[i] = 0.0
    for _ in range(iterations):
        change = 0.0
        for i in range(3):
            mu = mu0 if i == 0 else (mu1 if i == 1 else mu2)
            wd = W[4 * i]
            x = lam[i] - v[i] / wd
            x = x if x > -mu else -mu  # min(max(x, lo), hi) of Python floats
            new = x if x < mu else mu
            d = new - lam[i]
            if d != 0.0:
                v[0] += W[i] * d
                v[1] += W[3 + i] * d
                v[2] += W[6 + i] * d
                lam[i] = new
                g = abs(d) * wd
                change = g if g > change else change
        big = abs(v[0])
        big = abs(v[1]) if abs(v[1]) > big else big
        big = abs(v[2]) if abs(v[2]) > big else big
        if change <= 1e-15 * (1.0 + big):
            break


def _seen(th, cf, encoder, out):
    """What the controller sees of theta: Actuation.quantize_unchecked with encoder, else theta."""
    for i in range(3):
        if encoder:
            q = cf[CF_QUANTUM + i]
            x = th[i] / q
            out[i] = _sgn(x) * math.floor(abs(x) + 0.5) * q
        else:
            out[i] = th[i]


def _command(t, e, th, dth, cf, ci, nd, npar, nst, ref, stack, ps, out, ths, p, J, v, F, b, mask):
    """The controller between samples (RK4's stages, substeps): its torque at what it sees of (th, dth), clipped to
    the sample's allowed torque (Saturation.clip), into out. Returns a status."""
    _seen(th, cf, ci[CI_ENCODER] != 0, ths)
    st = _law(t, e, ths, dth, nd, ci[CI_NODES], npar, nst, ref, stack, p, J, v, F, b, mask)
    if st != ST_DONE:
        return st
    x0, x1, x2 = stack[0, 0], stack[0, 1], stack[0, 2]
    if not (np.isfinite(x0) and np.isfinite(x1) and np.isfinite(x2)):
        return ST_BAD_TORQUE
    if ci[CI_LIMIT] != 0:
        _clip(stack[0], ps[SS_ALLOWED:SS_ALLOWED + 3], out)
    else:
        out[0], out[1], out[2] = x0, x1, x2
    return ST_DONE


def _finite6(a, b):
    return (np.isfinite(a[0]) and np.isfinite(a[1]) and np.isfinite(a[2]) and np.isfinite(b[0])
            and np.isfinite(b[1]) and np.isfinite(b[2]))


def _run_plant(n, dt, ci, cf, x0, nd, npar, nst, ref, ps, theta, dtheta, tau, cmd, sat, thm, dthm, work, wind,
               stop_tau, stop_v, tool, info):
    """One run of phantom_pin.simulation.simulate's loop (one case's rows): returns its status (ST_*)."""
    method, zoh, m = ci[CI_METHOD], ci[CI_ZOH] != 0, ci[CI_SUBSTEPS]
    fmode, stiction, stops = ci[CI_FRICTION], ci[CI_STICTION] != 0, ci[CI_STOPS] != 0
    tool_f, encoder, backward, rotor = ci[CI_TOOL] != 0, ci[CI_ENCODER] != 0, ci[CI_BACKWARD] != 0, ci[CI_ROTOR] != 0
    limit, nnodes, full, tool_point = ci[CI_LIMIT], ci[CI_NODES], ci[CI_FULL] != 0, ci[CI_TOOL_POINT] != 0
    h = dt / m
    half = 0.5 * h if method == 2 else 0.0
    stack = np.zeros((max(nnodes, 1), 3))
    zero = np.zeros(3)
    th = x0[0:3].copy()
    dth = x0[3:6].copy()
    ths, dths, prev = np.zeros(3), np.zeros(3), np.zeros(3)
    u = np.zeros(3)
    a1, a2, a3, a4 = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    P1, P2, P3, P4 = np.zeros(5), np.zeros(5), np.zeros(5), np.zeros(5)
    th2, dth2, th3, dth3, th4, dth4 = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    vf, lam, b = np.zeros(3), np.zeros(3), np.zeros(3)
    mask = np.zeros(3, dtype=np.bool_)
    W = np.zeros(5)
    total, ts3, tt, fr, pp = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)  # _deriv's scratch
    J, Minv = np.zeros(9), np.zeros(9)
    cth, lp, lJ, lv, lF = np.zeros(3), np.zeros(3), np.zeros(9), np.zeros(3), np.zeros(3)  # the law's scratch
    beta = cf[15:29].copy()
    uA, uB, uC, uD = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)  # each stage's torque (copies, not aliases)
    e = 0  # evaluations of the law so far
    for k in range(n + 1):
        t = k * dt
        _seen(th, cf, encoder, ths)
        if backward:
            for j in range(3):
                dths[j] = x0[3 + j] if k == 0 else (ths[j] - prev[j]) / dt
        else:
            for j in range(3):
                dths[j] = dth[j]
        for j in range(3):
            prev[j] = ths[j]
        if full:
            for j in range(3):
                thm[k, j] = ths[j]
                dthm[k, j] = dths[j]
        st = _law(t, e, ths, dths, nd, nnodes, npar, nst, ref, stack, lp, lJ, lv, lF, b, mask)
        e += 1
        if st != ST_DONE:
            return st
        q0, q1, q2 = stack[0, 0], stack[0, 1], stack[0, 2]
        if not (np.isfinite(q0) and np.isfinite(q1) and np.isfinite(q2)):
            info[0] = t
            info[1], info[2], info[3] = q0, q1, q2
            return ST_BAD_TORQUE
        if full:
            cmd[k, 0], cmd[k, 1], cmd[k, 2] = q0, q1, q2
        if limit != 0:
            if _saturate(t, stack[0], cf[CF_LIMIT:CF_SIZE], ps, u, mask, b) != ST_DONE:
                return ST_UNSUPPORTED
            for j in range(3):
                sat[k, j] = mask[j]
            if limit == 2 and full:
                for j in range(3):
                    wind[k, j] = ps[SS_TW + j] + cf[CF_LIMIT + SL_THERMAL + 10]
        else:
            u[0], u[1], u[2] = q0, q1, q2
        for j in range(3):
            tau[k, j] = u[j]
        if tool_point:  # the true tool point (one_forward_kinematics' expressions)
            _tool_jacobian(th, cf[13], cf[14], lp, lJ)
            for j in range(3):
                tool[k, j] = lp[j]
        if full and stops:
            stop_v[k], _ = _stops(th, dth, cf, lv)
            for j in range(3):
                stop_tau[k, j] = lv[j]
        if k == n:
            break
        for j in range(m):
            ts = t + j * h
            if method == 0:  # RK4; its four stages written out: a call per stage passes every array (~0.1 us each)
                if zoh or j == 0:
                    uA[0], uA[1], uA[2] = u[0], u[1], u[2]
                else:
                    st = _command(ts, e, th, dth, cf, ci, nd, npar, nst, ref, stack, ps, uA, cth, lp, lJ, lv, lF, b,
                                  mask)
                    e += 1
                    if st != ST_DONE:
                        info[0] = ts
                        return st
                _deriv(th, dth, uA, cf, beta, fmode, stiction, stops, tool_f, rotor, zero, a1, P1, total, ts3, tt, fr,
                       pp, J, Minv)
                for r in range(3):
                    th2[r] = th[r] + 0.5 * h * dth[r]
                    dth2[r] = dth[r] + 0.5 * h * a1[r]
                if zoh:
                    uB[0], uB[1], uB[2] = u[0], u[1], u[2]
                else:
                    st = _command(ts + 0.5 * h, e, th2, dth2, cf, ci, nd, npar, nst, ref, stack, ps, uB, cth, lp, lJ,
                                  lv, lF, b, mask)
                    e += 1
                    if st != ST_DONE:
                        info[0] = ts + 0.5 * h
                        return st
                _deriv(th2, dth2, uB, cf, beta, fmode, stiction, stops, tool_f, rotor, zero, a2, P2, total, ts3, tt,
                       fr, pp, J, Minv)
                for r in range(3):
                    th3[r] = th[r] + 0.5 * h * dth2[r]
                    dth3[r] = dth[r] + 0.5 * h * a2[r]
                if zoh:
                    uC[0], uC[1], uC[2] = u[0], u[1], u[2]
                else:
                    st = _command(ts + 0.5 * h, e, th3, dth3, cf, ci, nd, npar, nst, ref, stack, ps, uC, cth, lp, lJ,
                                  lv, lF, b, mask)
                    e += 1
                    if st != ST_DONE:
                        info[0] = ts + 0.5 * h
                        return st
                _deriv(th3, dth3, uC, cf, beta, fmode, stiction, stops, tool_f, rotor, zero, a3, P3, total, ts3, tt,
                       fr, pp, J, Minv)
                for r in range(3):
                    th4[r] = th[r] + h * dth3[r]
                    dth4[r] = dth[r] + h * a3[r]
                if zoh:
                    uD[0], uD[1], uD[2] = u[0], u[1], u[2]
                else:
                    st = _command(ts + h, e, th4, dth4, cf, ci, nd, npar, nst, ref, stack, ps, uD, cth, lp, lJ, lv,
                                  lF, b, mask)
                    e += 1
                    if st != ST_DONE:
                        info[0] = ts + h
                        return st
                _deriv(th4, dth4, uD, cf, beta, fmode, stiction, stops, tool_f, rotor, zero, a4, P4, total, ts3, tt,
                       fr, pp, J, Minv)
                for r in range(3):
                    x = th[r] + h / 6.0 * (dth[r] + 2.0 * dth2[r] + 2.0 * dth3[r] + dth4[r])
                    dth[r] = dth[r] + h / 6.0 * (a1[r] + 2.0 * a2[r] + 2.0 * a3[r] + a4[r])
                    th[r] = x
                for r in range(5):
                    W[r] = W[r] + h / 6.0 * (P1[r] + 2.0 * P2[r] + 2.0 * P3[r] + P4[r])
            else:  # semi-implicit Euler (half = 0) or Moreau's midpoint scheme (drift h/2, kick, drift h/2)
                for r in range(3):
                    th2[r] = th[r] + half * dth[r]
                if zoh or j == 0:
                    uA[0], uA[1], uA[2] = u[0], u[1], u[2]
                else:
                    st = _command(ts, e, th2, dth, cf, ci, nd, npar, nst, ref, stack, ps, uA, cth, lp, lJ, lv, lF, b,
                                  mask)
                    e += 1
                    if st != ST_DONE:
                        info[0] = ts
                        return st
                _deriv(th2, dth, uA, cf, beta, fmode, stiction, stops, tool_f, rotor, zero, a1, P1, total, ts3, tt, fr,
                       pp, J, Minv)
                if not stiction:
                    for r in range(3):
                        dth[r] = dth[r] + h * a1[r]
                else:
                    for r in range(3):
                        vf[r] = dth[r] + h * a1[r]
                    _impulse(Minv, vf, dth, h, cf, dth2, lam)
                    for r in range(3):  # v_free + M^-1 lambda (the matrix product, not PGS's running sum)
                        dth[r] = vf[r] + (Minv[3 * r] * lam[0] + Minv[3 * r + 1] * lam[1] + Minv[3 * r + 2] * lam[2])
                    P1[3] -= _dot3(lam, dth) / h  # dry friction's dissipation, -lambda . v / h >= 0
                for r in range(3):
                    th[r] = th2[r] + (h - half) * dth[r]
                for r in range(5):
                    W[r] = W[r] + h * P1[r]
            if not _finite6(th, dth):
                info[0] = ts + h
                info[1] = k  # the sample the diverging step started from
                return ST_DIVERGED
        for r in range(3):
            theta[k + 1, r] = th[r]
            dtheta[k + 1, r] = dth[r]
        if full:
            for r in range(5):
                work[k + 1, r] = W[r]
    return ST_DONE


def run_plants(cases, n, dt, ci, cf, x0, nd, npar, nst, ref, ps, theta, dtheta, tau, cmd, sat, thm, dthm, work, wind,
               stop_tau, stop_v, tool, status, info):
    """The runs ``cases`` (indices into the per-case rows) of n samples of dt [s] each: phantom_pin.fast.plant's
    arrays (the layouts above); records into the (N, n + 1, ...) outputs, statuses into status (N,), info (N, 4).
    Releases the GIL: phantom_pin.fast.plant runs chunks of the cases in threads."""
    for i in cases:
        theta[i, 0] = x0[i, 0:3]
        dtheta[i, 0] = x0[i, 3:6]
        status[i] = _run_plant(n, dt, ci[i], cf[i], x0[i], nd[i], npar[i], nst[i], ref[i], ps[i], theta[i],
                               dtheta[i], tau[i], cmd[i], sat[i], thm[i], dthm[i], work[i], wind[i], stop_tau[i],
                               stop_v[i], tool[i], info[i])


for _name in ("_max0", "_dot3", "_tool_jacobian_sc", "_tool_jacobian", "_jt", "_jv", "_stops", "_thermal_bound", "_thermal_advance",
              "_thermal_allowed", "_saturate", "_clip", "_seen", "_finite6"):
    globals()[_name] = _jit(globals()[_name])
for _name in ("_deriv", "_law"):  # the hot path (a call passes every array argument: ~0.1 us a stage)
    globals()[_name] = _jit(globals()[_name])
for _name in ("_impulse", "_command", "_run_plant"):  # called from several places: not inlined
    globals()[_name] = _jit(globals()[_name])
#: The compiled plant (phantom_pin.fast.plant).
PLANT = _jit(run_plants, nogil=True)

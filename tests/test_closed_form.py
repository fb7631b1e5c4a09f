"""phantom_pin.closed_form: kinematics eq. (3)-(6) and dynamics eq. (7)-(17), checked by independent routes."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from phantom_description.device_data import load_device_data
from phantom_description.kinematics import tool_pose
from phantom_pin import closed_form as cf

RNG = np.random.default_rng(20240611)
N = 64
TH = RNG.uniform(-np.pi, np.pi, (N, 3))
DQ = RNG.normal(size=(N, 3))
DDQ = RNG.normal(size=(N, 3))


def _vee_twist(Xi: np.ndarray) -> np.ndarray:
    """(v; w) of a 4x4 twist matrix [[w^, v], [0, 0]]."""
    return np.concatenate([Xi[..., :3, 3], np.stack([Xi[..., 2, 1], Xi[..., 0, 2], Xi[..., 1, 0]], -1)], -1)


# --- data and defaults ----------------------------------------------------------------------------------------


def test_pi_and_lengths_come_from_the_data_file():
    d = load_device_data()
    np.testing.assert_array_equal(cf.PI, d.pi_table2)
    assert cf.PI.shape == (18,) and not cf.PI.flags.writeable
    assert (cf.L1, cf.L2) == (d.lengths()["l1"], d.lengths()["l2"])


# --- kinematics -------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("length_set", ["default", "cad"])
def test_fk_equals_table1_chain(length_set):
    """Eq. (3)-(4) (closed form) against the Table 1 D-H product (phantom_description): 1e-15 m, rounding only."""
    T = cf.forward_kinematics(TH, lengths=length_set)
    np.testing.assert_allclose(T, tool_pose(TH, length_set=length_set), rtol=0, atol=1e-15)


def test_fk_basic_properties():
    """Zero configuration: {t} = {s} (paper Sec. 2); R orthonormal with det 1 (to rounding, 1e-15)."""
    np.testing.assert_allclose(cf.forward_kinematics(np.zeros(3)), np.eye(4), atol=1e-16)
    R = cf.forward_kinematics(TH)[..., :3, :3]
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-15)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-15)


def test_fk_length_arguments():
    L = load_device_data().lengths("cad")
    a = cf.forward_kinematics(TH, lengths=L)
    b = cf.forward_kinematics(TH, L["l1"], L["l2"])
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="lengths"):
        cf.forward_kinematics(TH, l1=0.2, lengths="cad")
    with pytest.raises(ValueError, match="l1"):
        cf.forward_kinematics(TH, l1=-0.2)
    with pytest.raises(ValueError, match="l2"):
        cf.forward_kinematics(TH, l2=float("nan"))


def _fd_twists(theta, body: bool, h=1e-6):
    """Columns of J^s (dT/dth_i T^-1) or J^b (T^-1 dT/dth_i) by central differences of FK."""
    T = cf.forward_kinematics(theta)
    Tinv = np.linalg.inv(T)
    cols = []
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        dT = (cf.forward_kinematics(theta + e) - cf.forward_kinematics(theta - e)) / (2 * h)
        cols.append(_vee_twist(Tinv @ dT if body else dT @ Tinv))
    return np.stack(cols, axis=-1)


def test_spatial_jacobian_vs_finite_differences():
    """Central differences (h = 1e-6: truncation ~h^2 ~ 1e-12, rounding ~1e-16/h ~ 1e-10) agree to 1e-8."""
    np.testing.assert_allclose(cf.spatial_jacobian(TH), _fd_twists(TH, body=False), rtol=0, atol=1e-8)


def test_body_jacobian_vs_finite_differences_and_adjoint():
    """J^b against T^-1 dT (FD, tolerance as above) and against Ad_{g^-1} J^s built from FK and J^s (1e-15, rounding)."""
    np.testing.assert_allclose(cf.body_jacobian(TH), _fd_twists(TH, body=True), rtol=0, atol=1e-8)
    T = cf.forward_kinematics(TH)
    R, p = T[..., :3, :3], T[..., :3, 3]
    Rt = np.swapaxes(R, -1, -2)
    phat = np.zeros(p.shape + (3,))
    phat[..., 0, 1], phat[..., 0, 2], phat[..., 1, 2] = -p[..., 2], p[..., 1], -p[..., 0]
    phat -= np.swapaxes(phat, -1, -2)
    Ad_inv = np.zeros(p.shape[:-1] + (6, 6))
    Ad_inv[..., :3, :3], Ad_inv[..., :3, 3:], Ad_inv[..., 3:, 3:] = Rt, -Rt @ phat, Rt
    np.testing.assert_allclose(cf.body_jacobian(TH), Ad_inv @ cf.spatial_jacobian(TH), rtol=0, atol=1e-15)


def _sym_fk():
    t1, t2, t3, l1, l2 = sp.symbols("theta1:4 l1 l2", real=True)
    c, s = sp.cos, sp.sin
    R = sp.Matrix([[c(t1), -s(t1) * s(t3), s(t1) * c(t3)], [0, c(t3), s(t3)], [-s(t1), -c(t1) * s(t3), c(t1) * c(t3)]])
    r = l1 * c(t2) + l2 * s(t3)
    p = sp.Matrix([s(t1) * r, l2 + l1 * s(t2) - l2 * c(t3), -l1 + c(t1) * r])
    return (t1, t2, t3), (l1, l2), R, p


def test_eq5_as_printed_is_correct_symbolic():
    """J^s derived from eq. (3)-(4) (w^ = dR R^T, v = dp - w x p) equals eq. (5) as printed, exactly."""
    th, (l1, l2), R, p = _sym_fk()
    t1, t2, t3 = th
    c, s = sp.cos, sp.sin
    printed = sp.Matrix([
        [l1, -l1 * s(t1) * s(t2), s(t1) * (l2 + l1 * s(t2))],
        [0, l1 * c(t2), l1 * (c(t1) - c(t2))],
        [0, -l1 * c(t1) * s(t2), c(t1) * (l2 + l1 * s(t2))],
        [0, 0, -c(t1)],
        [1, 0, 0],
        [0, 0, s(t1)],
    ])
    for i, t in enumerate(th):
        W = (R.diff(t) * R.T).applyfunc(sp.simplify)
        w = sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])
        v = p.diff(t) - w.cross(p)
        assert (sp.Matrix.vstack(v, w) - printed[:, i]).applyfunc(sp.simplify) == sp.zeros(6, 1)


def test_eq6_recovered_symbolic():
    """Erratum E2: J^b = Ad_{g^-1} J^s (v_b = R^T dp, w_b^ = R^T dR) is the recovered eq. (6), exactly."""
    th, (l1, l2), R, p = _sym_fk()
    t1, t2, t3 = th
    c, s = sp.cos, sp.sin
    recovered = sp.Matrix([
        [l1 * c(t2) + l2 * s(t3), 0, 0],
        [0, l1 * c(t2 - t3), 0],
        [0, -l1 * s(t2 - t3), l2],
        [0, 0, -1],
        [c(t3), 0, 0],
        [s(t3), 0, 0],
    ])
    for i, t in enumerate(th):
        W = (R.T * R.diff(t)).applyfunc(sp.simplify)
        col = sp.Matrix.vstack(R.T * p.diff(t), sp.Matrix([W[2, 1], W[0, 2], W[1, 0]]))
        assert (col - recovered[:, i]).applyfunc(sp.simplify) == sp.zeros(6, 1)


# --- dynamics ---------------------------------------------------------------------------------------------------


def test_regressor_shapes_and_blocks():
    Y = cf.regressor(TH, DQ, DDQ)
    assert Y.shape == (N, 3, 18)
    np.testing.assert_array_equal(Y[..., :12], cf.regressor_dynamic(TH, DQ, DDQ))
    np.testing.assert_array_equal(Y[..., 12:], cf.regressor_friction(DQ))
    Yf = cf.regressor_friction(np.array([0.0, -2.0, 3.0]))
    np.testing.assert_array_equal(Yf, [[0, 0, 0, 0, 0, 0], [0, -1, 0, 0, -2, 0], [0, 0, 1, 0, 0, 3]])


def test_inverse_dynamics_equals_regressor_times_pi():
    """Eq. (15) two ways: direct M, C, N evaluation vs Y @ pi; 1e-14 of |tau| (different summation order)."""
    for pi in (cf.PI, RNG.normal(size=18) * 1e-3):
        tau = cf.inverse_dynamics(TH, DQ, DDQ, pi)
        ref = cf.regressor(TH, DQ, DDQ) @ pi
        np.testing.assert_allclose(tau, ref, rtol=0, atol=1e-14 * np.abs(ref).max())


def test_inverse_dynamics_equals_m_c_n_plus_friction():
    """tau = M ddq + C dq + N + pi_fc sgn(dq) + pi_fv dq (eq. 7 + eq. 11), to rounding (1e-15 relative)."""
    tau = cf.inverse_dynamics(TH, DQ, DDQ)
    M, C, Nv = cf.mass_matrix(TH), cf.coriolis_matrix(TH, DQ), cf.gravity(TH)
    ref = (M @ DDQ[..., None] + C @ DQ[..., None])[..., 0] + Nv + cf.PI[12:15] * np.sign(DQ) + cf.PI[15:] * DQ
    np.testing.assert_allclose(tau, ref, rtol=0, atol=1e-15 * np.abs(ref).max())


def test_mass_matrix_and_gravity_from_the_regressor():
    """M's columns are Y_d(theta, 0, e_j) pi_d and N = Y_d(theta, 0, 0) pi_d (the regressor read another way)."""
    pid = cf.PI[:12]
    zero = np.zeros_like(TH)
    Nref = cf.regressor_dynamic(TH, zero, zero) @ pid
    np.testing.assert_allclose(cf.gravity(TH), Nref, rtol=0, atol=1e-16)
    cols = [cf.regressor_dynamic(TH, zero, np.eye(3)[j]) @ pid - Nref for j in range(3)]
    np.testing.assert_allclose(cf.mass_matrix(TH), np.stack(cols, -1), rtol=0, atol=1e-17)


def test_mass_matrix_symmetric_positive_definite_for_table2_in_limits():
    d = load_device_data()
    lim = d.theta_limits
    th = RNG.uniform(lim[:, 0], lim[:, 1], (2000, 3))
    M = cf.mass_matrix(th)
    np.testing.assert_array_equal(M, np.swapaxes(M, -1, -2))
    assert np.linalg.eigvalsh(M).min() > 0


def test_regressor_linearity():
    """Y_d is affine in ddtheta and, at ddtheta = 0, its velocity part is quadratic in dtheta; tau is linear in pi."""
    zero = np.zeros_like(DDQ)
    base = cf.regressor_dynamic(TH, DQ, zero)
    a, b = 0.7, -1.3
    lhs = cf.regressor_dynamic(TH, DQ, a * DDQ + b * DQ) - base
    rhs = a * (cf.regressor_dynamic(TH, DQ, DDQ) - base) + b * (cf.regressor_dynamic(TH, DQ, DQ) - base)
    np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-14)
    grav = cf.regressor_dynamic(TH, zero, zero)
    np.testing.assert_allclose(cf.regressor_dynamic(TH, 3.0 * DQ, zero) - grav, 9.0 * (base - grav), rtol=0, atol=1e-13)
    p1, p2 = RNG.normal(size=(2, 18))
    np.testing.assert_allclose(cf.inverse_dynamics(TH, DQ, DDQ, a * p1 + b * p2),
                               a * cf.inverse_dynamics(TH, DQ, DDQ, p1) + b * cf.inverse_dynamics(TH, DQ, DDQ, p2),
                               rtol=0, atol=1e-13)


def test_coriolis_matches_velocity_part_and_is_christoffel():
    """C dq = tau(theta, dq, 0) - N - friction; C = Christoffel form of FD derivatives of M (h = 1e-6, 1e-9)."""
    zero = np.zeros_like(DQ)
    pi = np.array(cf.PI)
    pi[12:] = 0
    Cdq = (cf.coriolis_matrix(TH, DQ, pi) @ DQ[..., None])[..., 0]
    np.testing.assert_allclose(Cdq, cf.inverse_dynamics(TH, DQ, zero, pi) - cf.gravity(TH, pi), rtol=0, atol=1e-16)
    h = 1e-6
    dM = np.stack([(cf.mass_matrix(TH + h * np.eye(3)[i]) - cf.mass_matrix(TH - h * np.eye(3)[i])) / (2 * h)
                   for i in range(3)], axis=1)  # (N, i, k, j) = dM_kj / dq_i
    Gamma = 0.5 * (dM + np.einsum("nikj->njki", dM) - np.einsum("nkij->nikj", dM))
    # Gamma[n, i, k, j] = 1/2 (d_i M_kj + d_j M_ki - d_k M_ij); C_kj = sum_i Gamma_ikj dq_i
    C = np.einsum("nikj,ni->nkj", Gamma, DQ)
    np.testing.assert_allclose(cf.coriolis_matrix(TH, DQ), C, rtol=0, atol=1e-9 * np.abs(cf.PI[:12]).max())


def test_vectorised_one_million_states_and_broadcasting():
    """1e6 states in one call (no Python loop); broadcasting of leading axes; same values as single calls."""
    n = 1_000_000
    rng = np.random.default_rng(1)
    th, dq, ddq = rng.uniform(-1, 1, (3, n, 3))
    tau = cf.inverse_dynamics(th, dq, ddq)
    assert tau.shape == (n, 3) and np.all(np.isfinite(tau))
    for k in (0, 12345, n - 1):
        np.testing.assert_array_equal(tau[k], cf.inverse_dynamics(th[k], dq[k], ddq[k]))
    out = cf.inverse_dynamics(TH[:5, None, :], DQ[None, :4, :], DDQ[0])
    assert out.shape == (5, 4, 3)
    np.testing.assert_allclose(out[2, 3], cf.inverse_dynamics(TH[2], DQ[3], DDQ[0]), rtol=0, atol=1e-18)
    assert cf.mass_matrix(TH.reshape(8, 8, 3)).shape == (8, 8, 3, 3)
    assert cf.body_jacobian(TH.reshape(4, 16, 3)).shape == (4, 16, 6, 3)
    assert cf.regressor(TH[:3], DQ[:3], DDQ[:3]).shape == (3, 3, 18)


# --- bad input --------------------------------------------------------------------------------------------------

FUNCS_THETA = [cf.forward_kinematics, cf.spatial_jacobian, cf.body_jacobian, cf.mass_matrix, cf.gravity]


@pytest.mark.parametrize("f", FUNCS_THETA)
@pytest.mark.parametrize("bad", [np.zeros(2), np.zeros((4, 2)), 1.0, [np.nan, 0, 0], [0, np.inf, 0], "abc"])
def test_bad_theta(f, bad):
    with pytest.raises(ValueError, match="theta"):
        f(bad)


@pytest.mark.parametrize("name", ["theta", "dtheta", "ddtheta"])
@pytest.mark.parametrize("bad", [np.zeros(4), [0, 0, np.nan], [-np.inf, 0, 0]])
def test_bad_states(name, bad):
    args = {"theta": np.zeros(3), "dtheta": np.zeros(3), "ddtheta": np.zeros(3)}
    args[name] = bad
    for f in (cf.inverse_dynamics, cf.regressor, cf.regressor_dynamic):
        with pytest.raises(ValueError, match=name):
            f(**args)


def test_non_broadcastable_states():
    with pytest.raises(ValueError, match="dtheta"):
        cf.inverse_dynamics(np.zeros((4, 3)), np.zeros((5, 3)), np.zeros(3))


@pytest.mark.parametrize("bad", [np.zeros(12), np.zeros(19), np.zeros((18, 1)), np.r_[np.zeros(17), np.nan], "x"])
def test_bad_pi(bad):
    for f in (lambda p: cf.inverse_dynamics(np.zeros(3), np.zeros(3), np.zeros(3), p),
              lambda p: cf.mass_matrix(np.zeros(3), p), lambda p: cf.gravity(np.zeros(3), p),
              lambda p: cf.coriolis_matrix(np.zeros(3), np.zeros(3), p)):
        with pytest.raises(ValueError, match="pi"):
            f(bad)

"""phantom_pin.closed_form.inverse_kinematics: eq. (4) inverted, branch chosen inside the joint limits."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_description.device_data import load_device_data
from phantom_pin import closed_form as cf

DATA = load_device_data()
LIM, PLIM = DATA.theta_limits, DATA.parallelogram_limits
O = np.array([0.0, cf.L2, -cf.L1])  # the shoulder in {s} (docs/conventions.md)


def _sample_in_limits(n, lim=LIM, plim=PLIM, seed=0):
    rng = np.random.default_rng(seed)
    th = rng.uniform(lim[:, 0], lim[:, 1], (4 * n, 3))
    d = th[:, 1] - th[:, 2]
    th = th[(d >= plim[0]) & (d <= plim[1])][:n]
    assert len(th) == n
    return th


def _p(theta, **kw):
    return cf.forward_kinematics(theta, **kw)[..., :3, 3]


def test_round_trip_over_the_workspace():
    """theta in the limits -> FK -> IK -> theta: 1e-12 rad and 1e-12 m. Inside the parallelogram limits the
    elbow angle gamma stays in [-155, -35] deg, so acos/atan2 are well conditioned and errors are a few ulps."""
    th = _sample_in_limits(100_000)
    p = _p(th)
    th_ik = cf.inverse_kinematics(p)
    np.testing.assert_allclose(th_ik, th, rtol=0, atol=1e-12)
    np.testing.assert_allclose(_p(th_ik), p, rtol=0, atol=1e-12)


def test_round_trip_at_the_limit_corners():
    """The box corners of the joint limits (inclusive, tol 1e-10 rad) round-trip where the parallelogram allows."""
    corners = np.array(np.meshgrid(*LIM)).reshape(3, -1).T
    d = corners[:, 1] - corners[:, 2]
    corners = corners[(d >= PLIM[0]) & (d <= PLIM[1])]
    np.testing.assert_allclose(cf.inverse_kinematics(_p(corners)), corners, rtol=0, atol=1e-12)


def test_shapes_and_scalar_point():
    th = _sample_in_limits(60).reshape(3, 20, 3)
    assert cf.inverse_kinematics(_p(th)).shape == (3, 20, 3)
    np.testing.assert_allclose(cf.inverse_kinematics(np.zeros(3)), np.zeros(3), atol=1e-15)


def test_cad_lengths():
    th = _sample_in_limits(1000, seed=2)
    p = _p(th, lengths="cad")
    np.testing.assert_allclose(cf.inverse_kinematics(p, lengths="cad"), th, rtol=0, atol=1e-12)


def test_wide_limits_choose_a_valid_branch():
    """With mahilab's loose outer bounds several branches exist; the answer is within them and reaches p."""
    outer = DATA.outer_theta_limits
    th = _sample_in_limits(20_000, lim=outer, seed=3)
    p = _p(th)
    ik = cf.inverse_kinematics(p, theta_limits=outer)
    np.testing.assert_allclose(_p(ik), p, rtol=0, atol=1e-12)
    assert np.all((ik >= outer[:, 0] - 1e-10) & (ik <= outer[:, 1] + 1e-10))
    d = ik[:, 1] - ik[:, 2]
    assert np.all((d >= PLIM[0] - 1e-10) & (d <= PLIM[1] + 1e-10))
    # inside the parallelogram limits the branch is unique, so IK recovers theta itself
    np.testing.assert_allclose(ik, th, rtol=0, atol=1e-11)


def test_parallelogram_limit_is_enforced():
    """A pose within wide per-joint limits but with theta2 - theta3 = 70 deg (> 65) has no valid branch."""
    wide = np.radians([[-90, 90], [-124, 119], [-29, 214]])
    th = np.radians([0.0, 80.0, 10.0])
    with pytest.raises(ValueError, match="no inverse-kinematics branch inside the joint limits"):
        cf.inverse_kinematics(_p(th), theta_limits=wide)
    # widening the parallelogram limit admits it again
    ik = cf.inverse_kinematics(_p(th), theta_limits=wide, parallelogram_limits=np.radians([-55.0, 75.0]))
    np.testing.assert_allclose(ik, th, atol=1e-12)


def test_reachable_but_outside_joint_limits():
    th = np.radians([60.0, 10.0, 10.0])  # turret beyond +40 deg
    with pytest.raises(ValueError, match="joint limits.*first at index \\(1,\\)"):
        cf.inverse_kinematics(np.stack([np.zeros(3), _p(th)]))


@pytest.mark.parametrize("dist", [cf.L1 + cf.L2 + 1e-6, 0.5, abs(cf.L1 - cf.L2) - 1e-6, 0.0])
def test_unreachable_outside_annulus(dist):
    p = O + dist * np.array([0.0, 0.6, 0.8])
    with pytest.raises(ValueError, match="unreachable: outside the annulus"):
        cf.inverse_kinematics(p)


@pytest.mark.parametrize("bad", [np.zeros(2), np.zeros((3, 4)), [np.nan, 0, 0], [0, 0, np.inf], "p"])
def test_bad_p(bad):
    with pytest.raises(ValueError, match="p"):
        cf.inverse_kinematics(bad)


def test_bad_limits():
    with pytest.raises(ValueError, match="theta_limits"):
        cf.inverse_kinematics(np.zeros(3), theta_limits=np.zeros((2, 2)))
    with pytest.raises(ValueError, match="parallelogram_limits"):
        cf.inverse_kinematics(np.zeros(3), parallelogram_limits=[0.0, np.nan])

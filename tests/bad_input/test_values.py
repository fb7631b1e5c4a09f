"""Bad input, round 2 (issue 21): values. Numbers that parse in Python but not as urdfdom reads them, magnitudes
that would overflow the dynamics, and array kinds that numpy converts silently are refused with their kind named."""

from __future__ import annotations

import numpy as np
import pytest

from phantom_description.checks import as_vec3
from phantom_description.errors import ArgumentTypeError, URDFError
from phantom_description.paths import URDF_PATH


def _urdf_with(tmp_path, old: str, new: str):
    text = URDF_PATH.read_text(encoding="utf-8")
    assert old in text
    p = tmp_path / "arm.urdf"
    p.write_text(text.replace(old, new, 1), encoding="utf-8")
    return p


@pytest.mark.parametrize("written", ["0.36_159", "\u0660.\u0663\u0666", "0.36 ", "0x1p-2", "inf", "1e400"])
def test_a_mass_urdfdom_would_drop_is_refused(tmp_path, written):
    """urdfdom reads numbers with std::istringstream in the classic locale and drops a body whose mass fails to
    parse (mass 0, a warning only): Python's float() takes '_' separators, Arabic-Indic digits and trailing space."""
    import re

    from phantom_description.urdf_check import check_urdf

    text = URDF_PATH.read_text(encoding="utf-8")
    mass = re.search(r'<mass value="([^"]+)"', text).group(1)
    p = _urdf_with(tmp_path, f'<mass value="{mass}"', f'<mass value="{written}"')
    with pytest.raises(URDFError, match=r"mass value=.*must be (1 number\(s\) as urdfdom reads them|finite)"):
        check_urdf(p)


@pytest.mark.parametrize("pattern, value, bound", [(r'<mass value="[^"]+"', "1e308", "1e\\+06 kg"),
                                                   (r'ixx="[^"]+"', "1e300", "1e\\+06 kg m\\^2")])
def test_magnitudes_that_would_overflow_the_model_are_refused(tmp_path, pattern, value, bound):
    """A mass of 1e308 kg parses and is finite, but M = m l^2 overflows: bounded far beyond any robot's."""
    import re

    from phantom_description.urdf_check import check_urdf

    old = re.search(pattern, URDF_PATH.read_text(encoding="utf-8")).group(0)
    p = _urdf_with(tmp_path, old, re.sub(r'"[^"]+"', f'"{value}"', old))
    with pytest.raises(URDFError, match=rf"is beyond {bound}"):
        check_urdf(p)


def test_the_generated_urdf_still_passes():
    from phantom_description.urdf_check import check_urdf

    assert check_urdf(URDF_PATH) == URDF_PATH


@pytest.mark.parametrize("value, kind", [
    (np.array([1, 2, 3], dtype="datetime64[s]"), "datetime64 values"),
    (np.array([1, 2, 3], dtype="timedelta64[ms]"), "timedelta64 values"),
    (np.ma.array([0.1, 0.2, 0.3], mask=[0, 1, 0]), "a masked array"),
    (np.array([0.1, 0.2, 0.3j]), "complex numbers"),
    ([0.1, 0.2, 0.3j], "complex numbers"),
    (np.array([0.1, None, 0.3], dtype=object), "an element None"),
    (np.array([0.1, "0.2", 0.3], dtype=object), "an element '0.2'"),
    ([0.1, np.datetime64(1, "s"), 0.3], "an element np.datetime64"),
])
def test_array_kinds_numpy_converts_silently_are_refused(value, kind):
    with pytest.raises(ArgumentTypeError, match=rf"theta must be .*{kind}"):
        as_vec3(value, "theta")


def test_real_numbers_of_every_numpy_kind_pass():
    for x in ([0, 1, 2], np.array([0, 1, 2], dtype=np.int8), np.array([0.0, 1.0, 2.0], dtype=np.float32),
              np.array([0, 1, 2], dtype=object), [np.float64(0.1), np.int64(1), 2]):
        np.testing.assert_array_equal(as_vec3(x, "theta"), [0.0, 1.0, 2.0] if not isinstance(x, list) or
                                      x[0] == 0 else [0.1, 1.0, 2.0])


@pytest.mark.parametrize("counts", [np.array([2**63 + 5, 0, 0], dtype=np.uint64), np.array([2**60, 0, 0]),
                                    [2**70, 0, 0], np.array([-(2**62), 0, 0])])
def test_counts_beyond_their_exact_range_are_refused(counts):
    """int64 and uint64 counts beyond 2**53 would wrap (uint64 -> int64) or lose digits as float64."""
    from phantom_description.errors import ArgumentError
    from phantom_pin.device import counts_to_theta

    with pytest.raises(ArgumentError, match=r"counts must have \|counts\| <= 2\*\*53"):
        counts_to_theta(counts)


def test_counts_at_the_bound_are_exact():
    """At |counts| = 2**53 a count is still exact in float64: theta is the count times the quantum, to rounding."""
    from phantom_pin.device import counts_to_theta, default_device

    c = np.array([2**53, -(2**53), 7], dtype=np.int64)
    q = default_device().quantum
    np.testing.assert_allclose(counts_to_theta(c), c.astype(float) * q, rtol=1e-15, atol=0)


def test_batches_are_bounded_before_anything_is_allocated():
    """A broadcast view of 1e9 states costs no memory; a copy of it (or the result) would: refused up front."""
    import phantom_pin
    from phantom_pin import closed_form as cf
    from phantom_pin.capability import capability_grid
    from phantom_pin.fast import kernels

    huge = np.broadcast_to(np.zeros(3), (10**9, 3))
    match = r"holds 3000000000 numbers, more than one call takes \(10000000 states of 3, .*MAX_BATCH_STATES"
    for call in (lambda: cf.mass_matrix(huge), lambda: cf.regressor(huge, huge, huge),
                 lambda: cf.inverse_kinematics(huge), lambda: kernels.gravity(huge, np.ones(14)),
                 lambda: phantom_pin.load().inverse_dynamics_batch(huge, huge, huge)):
        with pytest.raises(ValueError, match=match):
            call()
    with pytest.raises(ValueError, match=r"n = 1000 is above the limit 215 \(grid points per axis"):
        capability_grid(1000)


def test_pybullet_base_pose_is_checked():
    import importlib.util

    if importlib.util.find_spec("pybullet") is None:
        pytest.skip("pybullet (the sim extra)")
    import pybullet

    import phantom_description as pd

    cid = pybullet.connect(pybullet.DIRECT)
    try:
        with pytest.raises(ValueError, match=r"base_position must be finite"):
            pd.load_pybullet(cid, base_position=(0.0, float("nan"), 0.0))
        with pytest.raises(ValueError, match=r"base_orientation must be a finite, non-zero quaternion .*norm 0"):
            pd.load_pybullet(cid, base_orientation=(0.0, 0.0, 0.0, 0.0))
        assert pybullet.getNumBodies(physicsClientId=cid) == 0  # nothing loaded by the refused calls
        assert pd.load_pybullet(cid, base_orientation=(0.0, 0.0, 0.0, 2.0)) >= 0  # normalised, like PyBullet
    finally:
        pybullet.disconnect(cid)


def test_load_pinocchio_mimic_must_be_a_bool():
    import phantom_description as pd

    with pytest.raises(TypeError, match=r"mimic must be True or False, got str 'no'"):
        pd.load_pinocchio(mimic="no")


# --- magnitudes that used to overflow into inf or warning spam before the error -------------------------------------


def test_a_huge_direction_is_normalised_without_overflow():
    """directional_force_limit normalises any non-zero direction: 1e300 or 1e-300 along x is x (no overflow, no
    underflow to a zero norm); a zero direction names its index."""
    import warnings

    from phantom_pin.capability import directional_force_limit

    theta = [0.0, 0.3, 0.15]
    ref = directional_force_limit(theta, [1.0, 0.0, 0.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning fails the test
        for scale in (1e300, 1e-300, 2.0):
            assert directional_force_limit(theta, [scale, 0.0, 0.0]) == ref
        with pytest.raises(ValueError, match=r"direction must be non-zero.*flat index 1"):
            directional_force_limit(theta, [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])


@pytest.mark.parametrize("call, match", [
    (lambda: __import__("phantom_pin").closed_form.inverse_kinematics([1e300, 0.0, 0.0]), r"\|p\| = 1e\+300 m.*1000 m"),
    (lambda: __import__("phantom_pin").device.current_to_torque([1e300, 0.0, 0.0]), r"\|current\| = 1e\+300 A.*1000 A"),
    (lambda: __import__("phantom_pin").device.current_to_torque([2.0e3, 0.0, 0.0]), r"2000 A.*wrong unit"),
], ids=["ik_point", "current_huge", "current_in_mA"])
def test_points_and_currents_are_bounded_before_any_arithmetic(call, match):
    """A point 1e300 m away and a current of 1e300 A (or 2000: milliamperes) are wrong units, named, with no
    RuntimeWarning before the error."""
    import warnings

    from phantom_description.errors import ArgumentError

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ArgumentError, match=match):
            call()


def test_an_unreachable_point_names_its_true_distance():
    """Within the bound, |p - O| is computed without squaring (hypot): 900 m is reported as 900 m, not inf."""
    from phantom_pin.closed_form import inverse_kinematics

    with pytest.raises(ValueError, match=r"unreachable.*\|p - O\| = 900 m"):
        inverse_kinematics([900.0, 0.0, 0.0])


@pytest.mark.parametrize("kwargs, match", [
    ({"stick_speed": 1e300}, r"stick_speed must be in \[0, 10000\] rad/s"),
    ({"stick_speed": float("nan")}, r"stick_speed"),
    ({"iterations": 0}, r"iterations must be a positive integer"),
    ({"iterations": 10**9}, r"iterations"),
    ({"iterations": 2.5}, r"iterations"),
    ({"iterations": True}, r"iterations must be a positive integer.*bool"),
], ids=["speed_huge", "speed_nan", "iter_zero", "iter_huge", "iter_float", "iter_bool"])
def test_stiction_settings_are_bounded(kwargs, match):
    """Stick-slip friction: the stick speed is a speed (<= MAX_SPEED), the sweeps a bounded positive integer (1e9
    sweeps per step would hang a simulation)."""
    from phantom_description.errors import ArgumentError
    from phantom_pin.friction import Stiction

    with pytest.raises(ArgumentError, match=match):
        Stiction([0.1] * 3, [0.1] * 3, [0.0] * 3, **kwargs)


@pytest.mark.parametrize("flag", ["encoder", "damping_deadband", "orientation"])
@pytest.mark.parametrize("value", ["no", 0, 1.0, None, np.array([True])])
def test_teleoperation_flags_are_booleans(flag, value):
    """'no' (any non-empty string) used to be taken as True: a flag is True or False (numpy's bool too), refused
    before the run starts, naming the flag."""
    import phantom_pin as pp
    from phantom_pin.teleoperation import TeleopError

    with pytest.raises(TeleopError, match=rf"{flag} must be True or False"):
        pp.run_teleoperation("panda", duration=0.01, **{flag: value})


@pytest.mark.parametrize("writer", ["generate_urdf", "generate_mjcf"])
def test_both_writers_check_the_gimbal_arguments_alike(writer):
    """The URDF and MJCF writers build their parts in one place (urdf_writer.arm_parts): gimbal='yes' and a gimbal
    mass without the gimbal are refused by both (the MJCF writer took any truthy gimbal)."""
    from phantom_description import mjcf_writer, urdf_writer

    write = getattr(urdf_writer if writer == "generate_urdf" else mjcf_writer, writer)
    with pytest.raises(ArgumentTypeError, match="gimbal must be True or False"):
        write(gimbal="yes")
    with pytest.raises(ValueError, match="needs gimbal=True"):
        write(gimbal_mass=0.03)

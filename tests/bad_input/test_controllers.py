"""Bad input, round 2 (issue 21): what controllers return and what the plant is given. A controller's output is a
torque (3,) of real numbers, checked and named; a controller gets copies of the state; a NaN or inf command never
reaches a motor (zero torque, counted, warned) on either path of the plant; the plant's flags are booleans and its
tool force is bounded."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import phantom_pin as pp
from phantom_description.errors import ArgumentError, ArgumentTypeError, SaturationWarning
from phantom_pin import control
from phantom_pin.errors import CommandNotFiniteWarning

TH0 = np.array([0.0, 0.3, 0.15])
Z = np.zeros(3)


@pytest.fixture(scope="module")
def model():
    return pp.load()


def _sim(model, **kw):
    return pp.simulate(model, TH0, Z, 0.01, 1e-3, **kw)


@pytest.mark.parametrize("out, error, match", [
    (True, ArgumentTypeError, r"tau \(the controller \S*<lambda>\) at t = 0 s must be a real array.*bool"),
    (np.array([True, False, True]), ArgumentTypeError, r"tau \(the controller \S*<lambda>\) at t = 0 s must be real numbers.*booleans"),
    ([True, 0.0, 0.0], ArgumentTypeError, r"tau \(the controller \S*<lambda>\) at t = 0 s must be real numbers.*element True"),
    (np.array([1j, 0, 0]), ArgumentTypeError, r"\S*<lambda>.*complex numbers"),
    (np.array([1, 2, 3], dtype="datetime64[s]"), ArgumentTypeError, r"\S*<lambda>.*datetime64"),
    (np.array([1, 2, 3], dtype="timedelta64[s]"), ArgumentTypeError, r"\S*<lambda>.*timedelta64"),
    (np.ma.array([0.0, 0.0, 0.0], mask=[0, 1, 0]), ArgumentTypeError, r"\S*<lambda>.*masked array"),
    (np.array([object(), 0.0, 0.0], dtype=object), ArgumentTypeError, r"\S*<lambda>.*element"),
    (None, ArgumentTypeError, r"\S*<lambda>.*None"),
    ([0.0, 0.0], ArgumentError, r"tau \(the controller \S*<lambda>\) at t = 0 s must be a torque of shape \(3,\).*\(2,\)"),
    (np.zeros((1, 3)), ArgumentError, r"shape \(1, 3\)"),
    (np.array([np.nan, 0.0, 0.0]), ValueError, r"tau \(the controller \S*<lambda>\) returned a non-finite torque.*MotorSaturation"),
    (np.array([0.0, np.inf, 0.0]), ValueError, r"non-finite"),
], ids=["bool", "bool_array", "bool_in_list", "complex", "datetime", "timedelta", "masked", "object", "none", "short",
        "2d", "nan", "inf"])
def test_a_controllers_output_is_a_real_torque(model, out, error, match):
    """numpy turns True into 1 N m, drops an imaginary part or a mask and reads datetimes as their ticks: each is
    refused, naming the controller and the time (a Python controller runs on the Python path)."""
    with pytest.raises(error, match=match):
        _sim(model, tau=lambda t, th, dth: out)


def test_a_controller_writing_into_its_arguments_does_not_move_the_plant(model):
    """Controllers get copies of the state: one that overwrites theta and dtheta in place gives the run of one that
    does not (before, the integrator's own arrays were handed over)."""
    g = control.GravityCompensation(model)

    def vandal(t, th, dth):
        tau = g(t, th, dth)
        th[:] = 99.0
        dth[:] = -99.0
        return tau

    for hold in (False, True):
        clean = _sim(model, tau=lambda t, th, dth: g(t, th, dth), zero_order_hold=hold)
        dirty = _sim(model, tau=vandal, zero_order_hold=hold)
        np.testing.assert_array_equal(dirty.theta, clean.theta)
        np.testing.assert_array_equal(dirty.dtheta, clean.dtheta)


@pytest.mark.parametrize("engine", ["auto", "python"])
def test_a_nan_command_becomes_zero_torque_counted_and_warned(model, engine):
    """A computed-torque law whose reference turns NaN after 5 ms, inside MotorSaturation: the motors get zero
    torque from then on (not NaN, and the run does not stop), every such sample is counted and one
    CommandNotFiniteWarning names the time. On the compiled path the kernel hands the run back to the Python path,
    which applies the rule (result.path says so)."""
    def ref(t):
        return (np.full(3, np.nan) if t > 0.005 else TH0, Z, Z)

    law = control.MotorSaturation(control.ComputedTorque(model, ref, 10.0, 1.0))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = _sim(model, tau=law, zero_order_hold=True, engine=engine)
    nonfinite = [w for w in caught if issubclass(w.category, CommandNotFiniteWarning)]
    assert len(nonfinite) == 1 and "t = 0.006 s" in str(nonfinite[0].message), [str(w.message) for w in caught]
    assert r.path == "python"
    if engine == "auto":
        assert "non-finite" in r.path_note
    assert np.isfinite(r.tau).all() and np.isfinite(r.theta).all()
    k = int(round(0.006 / 1e-3))
    np.testing.assert_array_equal(r.tau[k:], 0.0)  # zero torque on every joint from the first NaN sample on
    assert law.nonfinite.tolist() == [5, 5, 5]  # the samples at 6, 7, 8, 9 and 10 ms and law.first_nonfinite_time == pytest.approx(0.006)
    assert np.isfinite(r.tau[:k]).all() and np.any(r.tau[:k] != 0.0)


def test_saturation_zeroes_only_the_joint_that_is_not_finite():
    """One joint NaN, the others within the limit: those pass unchanged; a sum that overflows (three huge finite
    commands) is clipped, not zeroed."""
    sat = control.Saturation("peak")
    with pytest.warns(CommandNotFiniteWarning, match=r"theta2"):
        out = sat.apply(0.0, np.array([0.01, np.inf, -0.02]))
    assert out.tolist() == [0.01, 0.0, -0.02] and sat.nonfinite.tolist() == [0, 1, 0]
    with warnings.catch_warnings():
        warnings.simplefilter("error", CommandNotFiniteWarning)  # the first warned; later ones only counted
        warnings.simplefilter("ignore", SaturationWarning)  # the clip of 1e308 N m (asserted below)
        sat.apply(1e-3, np.array([np.nan, 0.0, 0.0]))
        big = sat.apply(2e-3, np.array([1e308, 1e308, 1e308]))
    assert sat.nonfinite.tolist() == [1, 1, 0] and sat.count.tolist() == [1, 1, 1]
    np.testing.assert_array_equal(big, sat.allowed)
    np.testing.assert_array_equal(sat.clip(np.array([np.nan, 1e9, -1e9])), [0.0, sat.allowed[1], -sat.allowed[2]])


def test_a_haptic_step_never_outputs_a_nan_current(model):
    """A wall (a subclass of the user's) that returns NaN: HapticLoop.step's currents are finite, that joint's zero,
    and the fault is warned and counted."""
    class BrokenWall(control.VirtualWall):
        def __call__(self, t, theta, dtheta):
            return np.array([np.nan, 0.0, 0.0])

    loop = pp.HapticLoop(model, BrokenWall(model, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 1000.0))
    with pytest.warns(CommandNotFiniteWarning):
        currents = loop.step([1200, -300, 800])
    assert np.isfinite(currents).all() and currents[0] == 0.0


@pytest.mark.parametrize("flag", ["encoder", "rotor_inertia", "zero_order_hold", "stops"])
@pytest.mark.parametrize("value", ["no", 0, 1.0])
def test_plant_flags_are_booleans(model, flag, value):
    """'no' used to be taken as True by encoder= and rotor_inertia=: every flag is True or False (stops also a
    JointStops), refused naming the flag."""
    with pytest.raises(ArgumentTypeError, match=rf"{flag} must be True(,| or) False"):
        _sim(model, **{flag: value})


def test_plant_flags_accept_numpy_booleans(model):
    a = _sim(model, encoder=np.True_, rotor_inertia=np.False_, stops=np.True_)
    b = _sim(model, encoder=True, rotor_inertia=False, stops=True)
    np.testing.assert_array_equal(a.theta, b.theta)


@pytest.mark.parametrize("force, match", [
    ([1e200, 0.0, 0.0], r"\|tool_force\| = 1e\+200 N.*10000 N"),
    ([-2e4, 0.0, 0.0], r"20000 N"),
    (lambda t, th, dth: np.array([0.0, 1e300, 0.0]), r"tool_force \(\S*<lambda>\) at t = 0 s.*1e\+300 N"),
    (lambda t, th, dth: [0.0, np.nan, 0.0], r"tool_force \(\S*<lambda>\) at t = 0 s.*finite"),
    (lambda t, th, dth: [True, 0.0, 0.0], r"tool_force \(\S*<lambda>\).*element True"),
], ids=["huge", "wrong_unit", "callable_huge", "callable_nan", "callable_bool"])
def test_the_tool_force_is_bounded_before_the_run(model, force, match):
    """A tool force of 1e200 N used to overflow the dynamics (RuntimeWarnings, then SimulationDiverged): it is a
    wrong unit, named, with no RuntimeWarning first."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with pytest.raises(ArgumentError, match=match):
            _sim(model, tool_force=force)


@pytest.mark.parametrize("make, match", [
    (lambda m: control.Spring(m, [0.0, 0.0, 0.0], 1e300), r"stiffness must be in \[0, 1e\+09\] N/m"),
    (lambda m: control.Spring(m, [0.0, 0.0, 0.0], 100.0, damping=1e12), r"damping must be in \[0, 1e\+06\] N s/m"),
    (lambda m: control.Spring(m, [1e300, 0.0, 0.0], 100.0), r"\|anchor\| = 1e\+300 m.*1000 m"),
    (lambda m: control.VirtualWall(m, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 1e300), r"stiffness must be in"),
    (lambda m: control.VirtualWall(m, [0.0, 5e3, 0.0], [0.0, 1.0, 0.0], 1e3), r"\|point\| = 5000 m"),
], ids=["spring_k", "spring_b", "spring_anchor", "wall_k", "wall_point"])
def test_walls_and_springs_are_bounded(model, make, match):
    """k = 1e300 N/m (or an anchor 1e300 m away) passed and made inf, then NaN, torques: bounded far beyond any
    haptic wall (1e9 N/m, 1e6 N s/m, 1000 m)."""
    with pytest.raises(ArgumentError, match=match):
        make(model)


def test_the_servo_loop_refuses_a_boolean_torque_and_stops_at_zero():
    """On the real-device path a controller returning booleans (True = 1 N m to numpy) is a controller fault: the
    loop commands zero torque, stops (reason 'controller') and raises the error naming the controller."""
    from phantom_pin.hardware import ServoLoop, SimulatedDevice

    model = pp.load()
    loop = ServoLoop(SimulatedDevice(model, TH0), lambda t, th, dth: np.array([True, False, False]))
    with pytest.raises(ArgumentTypeError, match=r"controller \S*<lambda> at t = 0 s must be real numbers.*booleans"):
        loop.run(0.02)
    assert loop.record.stop_reason == "controller" and np.all(loop.record.tau[-1] == 0.0)

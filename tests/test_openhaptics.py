"""The OpenHaptics backend against an emulated libHD (tests/emulated_hd/emulated_hd.c, built here with gcc) driven by
the project's plant in simulated, deterministic time (tests/hd_emulator.py), plus one loose run on the emulation's
real scheduler thread. The ctypes path, units (mN m), signs, the scheduler, HD error codes, the safety stops, the
calibration fit and the `run` command's OpenHaptics path, all without a device.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import servo_helpers
from hd_emulator import OUTPUT_FORCE, OUTPUT_JOINT, EmulatedPremium, Emulator, build_emulator

from phantom_pin.control import GravityCompensation
from phantom_pin.device import HDConvention
from phantom_pin.errors import CalibrationError, DeviceError, SafetyStop
from phantom_pin.hardware import OpenHapticsDevice, ServoLoop, check_gravity_hold, fit_hd_calibration
from phantom_pin.hardware.calibration import calibrate_from_record

THETA0 = np.array([0.1, 0.2, 0.25])
HD_COMM_ERROR = 0x0302


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    return build_emulator(tmp_path_factory.mktemp("emulated_hd"))


@pytest.fixture()
def emu(library):
    e = Emulator(library)
    e.reset(virtual=True)
    yield e
    e.reset(virtual=True)


def holding_hand(model, theta0=THETA0, release=0.5, then=None):
    """servo_helpers.holding_hand at this module's start pose."""
    return servo_helpers.holding_hand(model, theta0, release, then)


def hd(library, **kw) -> OpenHapticsDevice:
    return OpenHapticsDevice(library=library, realtime=False, **kw)


def tool_drift(model, theta) -> float:
    p = np.array([model.fast.tool_point(t) for t in theta])  # unchecked: a failing run may press into a stop
    return float(np.max(np.linalg.norm(p - p[0], axis=1)))


# -- gravity compensation, the wall -----------------------------------------------------------------------------------

def test_gravity_compensation_holds_the_arm_through_the_emulated_hd(emu, library, model):
    """Released at the end of the ramp-in, the arm held by gravity compensation through the emulated HD (joint
    torques in mN m, the default convention (-1, +1, +1)) drifts less than 1 mm in 2 s, measured on the plant's
    true state and by the calibration module's check; with the sign of joint 2 wrong in the backend's convention
    the compensation adds to gravity and the arm moves far more (the test can fail). Measured: ~0.003 mm."""
    plant = EmulatedPremium(model, THETA0, hand=holding_hand(model))
    emu.attach(plant)
    result = check_gravity_hold(hd(library), GravityCompensation(model), hold=2.0, release_at=0.5)
    assert not plant.errors
    truth = plant.array("theta")[500:]
    assert result.passed and result.drift < 1e-3 and tool_drift(model, truth) < 1e-3, result.summary()
    assert not result.informative  # at THETA0 gravity is below the Coulomb friction: only a smooth plant tells
    assert len(result.record) == 2501 and emu.lib.emu_ticks() == 2501 and emu.lib.emu_frames() == 2501
    assert emu.output()[0] != OUTPUT_JOINT or np.all(emu.output()[1] == 0)  # stopped: nothing applied
    # joint 2's sign wrong: its torque pushes with gravity instead of against it
    emu.reset(virtual=True)
    plant = EmulatedPremium(model, THETA0, hand=holding_hand(model))
    emu.attach(plant)
    wrong = HDConvention(signs=(-1, -1, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            bad = check_gravity_hold(hd(library, convention=wrong), GravityCompensation(model), hold=1.0,
                                     release_at=0.5, workspace=False)
            assert not bad.passed
        except SafetyStop:
            pass
    assert tool_drift(model, plant.array("theta")[500:]) > 5e-3


def test_units_and_signs_against_the_plants_torque(emu, library, model):
    """A constant command tau on theta reaches the emulated device as HD joint torque 1000 s_i tau_i [mN m] and the
    plant, converting with the true convention, receives exactly tau; the backend reads theta = s j + o of the
    quantised true angle. Checked for the default convention and for a device whose convention is another one
    (signs (+1, -1, -1), offsets (0.05, -0.1, 0.2)) that the backend is told."""
    for conv in (HDConvention(), HDConvention(signs=(1, -1, -1), offsets=(0.05, -0.1, 0.2))):
        emu.reset(virtual=True)
        plant = EmulatedPremium(model, THETA0, truth=conv, playback=lambda t: THETA0)
        emu.attach(plant)
        tau = np.array([0.01, -0.02, 0.03])
        rec = ServoLoop(hd(library, convention=conv), lambda t, th, dth: tau, ramp_time=0.0).run(0.05)
        assert not plant.errors and rec.completed
        hd_t, applied = plant.array("hd_torque"), plant.array("tau")
        assert np.allclose(hd_t[:50], 1000.0 * np.array(conv.signs) * tau, rtol=0, atol=1e-12)
        assert np.allclose(applied[:50], tau, rtol=0, atol=1e-15) and np.all(applied[50] == 0)
        q = plant.quantize(THETA0)
        assert np.allclose(rec.theta, q, rtol=0, atol=1e-12)
        assert np.allclose(rec.raw["joint_angles"], conv.joint_angles(q), rtol=0, atol=1e-15)
        # the transform arrives column-major in mm and is kept as a matrix in m
        assert np.allclose(rec.raw["transform"][0][:3, 3], model.tool_point(THETA0), rtol=0, atol=1e-12)
        assert rec.gimbal is not None and np.allclose(rec.gimbal, [0.1, -0.2, 0.3])


def test_a_wall_is_rendered_through_the_emulated_hd(emu, library, model):
    """A 1000 N/m floor 10 mm below the start; after release a hand presses down with a force growing to 1 N
    (through a hand's damping): the tool settles 1 mm into the floor (to the encoder's ~30 um at the tool), and the
    HD torque is 1000 s (N + J_p^T F_wall) at every tick."""
    from phantom_pin.hardware.cli import FloorBelowStart

    def press(t, th, dth):
        _, Jp = model.fast.tool_point_jacobian(th)
        return np.array([0.0, -min(1.0, (t - 0.6) / 0.5) if t > 0.6 else 0.0, 0.0]) - 20.0 * (Jp @ dth)

    plant = EmulatedPremium(model, THETA0, hand=holding_hand(model, then=press))
    emu.attach(plant)
    floor = FloorBelowStart(model, depth=0.01, stiffness=1000.0)
    grav = GravityCompensation(model)
    rec = ServoLoop(hd(library), grav + floor).run(1.8)
    assert not plant.errors and rec.completed
    p = np.array([model.tool_point(t) for t in plant.array("theta")])
    depth = floor.wall.point[1] - p[:, 1]
    settled = depth[1500:]
    assert abs(settled.mean() - 1e-3) < 3e-5 and np.ptp(settled) < 6e-5, (settled.mean(), np.ptp(settled))
    n = len(rec) - 1
    expected = np.array([grav(0, th, d) + floor(0, th, d) for th, d in zip(rec.theta[:n], rec.dtheta[:n])])
    assert np.allclose(rec.tau_command[:n], expected, rtol=0, atol=1e-15)
    assert np.allclose(plant.array("hd_torque")[:n], 1000.0 * np.array([-1, 1, 1]) * rec.tau[:n], rtol=0, atol=1e-12)


def test_force_mode_holds_through_openhaptics_kinematics(emu, library, model):
    """output='force': the backend sends F = R J_p^-T tau [N] in HD's frame (here tilted 3 deg about x from {s}),
    the device maps it back with its own kinematics; gravity compensation holds the arm as in joint-torque mode."""
    tilt = np.radians(3.0)
    R = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)], [0, np.sin(tilt), np.cos(tilt)]])
    plant = EmulatedPremium(model, THETA0, rotation=R, hand=holding_hand(model))
    emu.attach(plant)
    rec = ServoLoop(hd(library, output="force", model=model, frame=R), GravityCompensation(model)).run(1.5)
    assert not plant.errors and rec.completed
    assert set(plant.array("mode")[:-1]) == {OUTPUT_FORCE}
    assert np.allclose(plant.array("tau")[: len(rec) - 1], rec.tau[:-1], rtol=0, atol=1e-12)
    assert tool_drift(model, plant.array("theta")[500:]) < 1e-3


# -- safety stops: torque zero first ------------------------------------------------------------------------------------

def test_a_velocity_spike_stops_the_loop_with_zero_torque(emu, library, model):
    """An angle glitch of 0.1 rad on joint 2 for one sample at tick 700: the velocity watchdog stops the loop at that
    tick; that frame commands zero, which the plant receives, and the device ends with no output."""
    plant = EmulatedPremium(model, THETA0, hand=holding_hand(model), spike=(700, 1, 0.1))
    emu.attach(plant)
    with pytest.raises(SafetyStop, match="velocity watchdog") as e:
        ServoLoop(hd(library), GravityCompensation(model)).run(2.0)
    rec = e.value.record
    assert e.value.reason == "velocity" and len(rec) == 701 and np.all(rec.tau[-1] == 0)
    applied = plant.array("tau")
    assert np.any(applied[699] != 0) and np.all(applied[700:] == 0)
    assert np.all(plant.array("hd_torque")[700] == 0)
    assert emu.lib.emu_running() == 0 and emu.lib.emu_initialized() == 0 and emu.lib.emu_force_output() == 0


def test_an_hd_error_stops_the_loop_with_zero_torque(emu, library, model):
    """HD_COMM_ERROR at tick 400: the servo callback commands zero in that frame and returns HD_CALLBACK_DONE; run()
    raises SafetyStop caused by DeviceError with the code, its name and OpenHaptics' text."""
    plant = EmulatedPremium(model, THETA0, hand=holding_hand(model))
    emu.attach(plant)
    emu.lib.emu_inject_error(400, HD_COMM_ERROR, 7)
    with pytest.raises(SafetyStop, match="HD_COMM_ERROR") as e:
        ServoLoop(hd(library), GravityCompensation(model)).run(1.0)
    cause = e.value.__cause__
    assert isinstance(cause, DeviceError) and cause.code == HD_COMM_ERROR and cause.internal_code == 7
    assert cause.code_name == "HD_COMM_ERROR" and "Communication Error" in str(cause)
    assert e.value.reason == "device" and len(e.value.record) == 400
    applied = plant.array("tau")
    assert np.any(applied[399] != 0) and np.all(applied[400:] == 0) and emu.lib.emu_scheduled() == 0


def test_ctrl_c_through_the_hd_scheduler(emu, library, model):
    plant = EmulatedPremium(model, THETA0, hand=holding_hand(model))
    emu.attach(plant)
    sent = []
    law = servo_helpers.gravity_law_interrupted_at(model, 0.2, sent)

    loop = ServoLoop(hd(library), law)
    with pytest.raises(KeyboardInterrupt):
        loop.run(1.0)
    n = len(loop.record)
    assert loop.record.stop_reason == "interrupt" and 201 <= n <= 203
    assert np.all(plant.array("tau")[n - 1:] == 0) and emu.lib.emu_running() == 0


# -- opening the device: every HD error checked ------------------------------------------------------------------

def test_open_refuses_what_the_device_reports(emu, library, model):
    law = GravityCompensation(model)
    emu.lib.emu_set_present(0)
    with pytest.raises(DeviceError, match="hdInitDevice.*HD_DEVICE_FAULT") as e:
        ServoLoop(hd(library), law).run(0.1)
    assert e.value.code == 0x0300
    emu.reset(virtual=True)
    with pytest.raises(DeviceError, match="HD_DEVICE_FAULT"):
        ServoLoop(hd(library, device_name="No Such Device"), law).run(0.1)
    with pytest.raises(DeviceError, match="hdSetSchedulerRate\\(1234\\).*HD_INVALID_VALUE"):
        ServoLoop(hd(library), law, rate=1234.0).run(0.1)
    assert emu.lib.emu_initialized() == 0  # released after the failure
    emu.lib.emu_set_model(b"PHANTOM Omni")
    with pytest.raises(DeviceError, match="'PHANTOM Omni' is not a PHANTOM Premium 1.5"):
        ServoLoop(hd(library), law).run(0.1)
    emu.reset(virtual=True)
    emu.lib.emu_set_calibration(0x5002)  # HD_CALIBRATION_NEEDS_MANUAL_INPUT
    with pytest.raises(DeviceError, match="reset position"):
        ServoLoop(hd(library), law).run(0.1)
    hd(library).update_calibration()
    assert emu.lib.emu_calibration_updates() == 1 and emu.lib.emu_initialized() == 0
    emu.attach(EmulatedPremium(model, THETA0, playback=lambda t: THETA0))
    assert ServoLoop(hd(library), law, rate=2000.0).run(0.05).completed  # 2 kHz: a rate the interface supports
    with pytest.raises(DeviceError, match="no such file"):
        OpenHapticsDevice(library=library.parent / "missing.so").open(1000.0)


def test_the_real_scheduler_thread(emu, library, model):
    """The emulation's own servo thread (clock_nanosleep at 1 kHz) calls the callback, as libHD's does: the run
    completes with one frame per tick and zero torque at the end. Loose: no timing is asserted."""
    emu.reset(virtual=False)
    plant = EmulatedPremium(model, THETA0, playback=lambda t: THETA0)
    emu.attach(plant)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a loaded machine overruns (TimingWarning)
        # a loaded machine may starve the thread for a while: a generous stall_timeout keeps this test about the path
        rec = ServoLoop(OpenHapticsDevice(library=library, stall_timeout=5.0), GravityCompensation(model)).run(0.3)
    assert rec.completed and len(rec) == 301 and rec.realtime and not plant.errors
    assert emu.lib.emu_frames() == 301 and emu.lib.emu_ticks() >= 301 and emu.lib.emu_running() == 0
    assert np.all(plant.array("tau")[300:] == 0) and "jitter_p99_us" in rec.summary()


# -- calibration -----------------------------------------------------------------------------------------------------

def _excursion(t):
    """Every joint through its range by hand: three incommensurate sines inside the limits."""
    return np.array([0.5 * np.sin(2.1 * t), 0.18 + 0.35 * np.sin(1.3 * t + 0.4), 0.22 + 0.2 * np.sin(1.7 * t + 1.1)])


def test_calibration_recovers_the_convention_and_frame_from_a_recorded_motion(emu, library, model):
    """A device whose convention is (+1, -1, +1), offsets (0.04, -0.12, 0.07) rad and whose HD frame is tilted
    (2 deg about x, -1.5 deg about z) and shifted (10, -120, 90) mm: a recorded motion of every joint through the
    emulated HD (zero torque, the backend assuming the default convention) gives them back to 1e-9, with residual
    ~0; the mirror-image signs (+1, +1, -1) fit as well and are ruled out by the joint limits. With OpenHaptics using the CAD lengths (0.20955, 0.169545 m) against the model's (0.215, 0.170 m), the fit
    absorbs what it can and the residual shows the rest (about 2 mm rms)."""
    a, c = np.radians(2.0), np.radians(-1.5)
    Rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    Rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    truth = HDConvention(signs=(1, -1, 1), offsets=(0.04, -0.12, 0.07))
    t = np.array([0.010, -0.120, 0.090])
    results = {}
    for lengths in (None, "cad"):
        emu.reset(virtual=True)
        plant = EmulatedPremium(model, _excursion(0.0), truth=truth, rotation=Rz @ Rx, translation=t,
                                playback=_excursion, hd_lengths=lengths, encoder=False)
        emu.attach(plant)
        rec = ServoLoop(hd(library), lambda tt, th, dth: np.zeros(3), workspace=False, max_velocity=None).run(4.0)
        results[lengths] = calibrate_from_record(rec)
    exact = results[None]
    assert exact.convention.signs == truth.signs
    assert np.allclose(exact.convention.offsets, truth.offsets, atol=1e-9)
    assert np.allclose(exact.rotation, Rz @ Rx, atol=1e-9) and np.allclose(exact.translation, t, atol=1e-9)
    assert exact.rms < 1e-9
    # the mirror image (theta1 + pi, pi - theta2, -theta3) fits as well: only the joint limits rule it out
    mirror = (truth.signs[0], -truth.signs[1], -truth.signs[2])
    assert exact.sign_rms[mirror] < 1e-9
    assert min(v for k, v in exact.sign_rms.items() if k not in (truth.signs, mirror)) > 1e-3
    cad = results["cad"]
    assert cad.convention.signs == truth.signs and 5e-4 < cad.rms < 5e-3, cad.summary()


def test_calibration_refuses_too_little_motion():
    j = np.zeros((50, 3))
    j[:, 1] = np.linspace(0, 0.5, 50)
    j[:, 2] = np.linspace(0, 0.3, 50)
    with pytest.raises(CalibrationError, match="joint 1 moved only 0.0000 rad"):
        fit_hd_calibration(j, np.zeros((50, 3)))
    with pytest.raises(CalibrationError, match="finite"):
        fit_hd_calibration(np.full((50, 3), np.nan), np.zeros((50, 3)))


# -- the command line ------------------------------------------------------------------------------------------------

def test_cli_run_openhaptics_against_the_emulated_library(emu, library, model, tmp_path, capsys):
    """`phantom-description run --backend openhaptics --library PATH`: the same library the test drives (one dlopen
    handle, one device), gravity compensation and the wall, exit 0 with the CSV written."""
    from phantom_pin.cli import main

    for controller in ("gravity", "wall"):
        emu.reset(virtual=True)
        plant = EmulatedPremium(model, THETA0, hand=holding_hand(model))
        emu.attach(plant)
        csv = tmp_path / f"{controller}.csv"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # simulated time: the wall-clock periods are batches (TimingWarning)
            assert main(["run", "--backend", "openhaptics", "--library", str(library), "--controller", controller,
                         "--duration", "0.6", "--csv", str(csv)]) == 0
        out = capsys.readouterr().out
        assert "601 ticks over 0.6 s, completed" in out and csv.is_file() and not plant.errors
    assert main(["run", "--backend", "openhaptics", "--library", str(library), "--fast"]) == 2


def test_hd_types_and_codes_are_openhaptics_own():
    """The ctypes declarations follow hdDefines.h / hdScheduler.h: HDErrorInfo 12 bytes by value, C longs for HDlong
    and the scheduler handle, the error codes (HD_INVALID_OPERATION is 0x0102, not pyOpenHaptics' 0x0103)."""
    import ctypes

    from phantom_pin.hardware import hd_api as hd

    assert ctypes.sizeof(hd.HDErrorInfo) == 12 and hd.PROTOTYPES["hdGetError"][0] is hd.HDErrorInfo
    assert hd.HDlong is ctypes.c_long and hd.HDSchedulerHandle is ctypes.c_ulong and hd.HDboolean is ctypes.c_ubyte
    assert hd.PROTOTYPES["hdScheduleAsynchronous"][0] is ctypes.c_ulong
    assert hd.error_name(0x0102) == "HD_INVALID_OPERATION" and hd.error_name(0x0103) == "HD_INVALID_INPUT_TYPE"
    assert hd.error_name(0x0999) == "HD_UNKNOWN_ERROR_0x0999" and hd.HD_DEFAULT_SCHEDULER_PRIORITY == 32767
    assert (hd.HD_CURRENT_JOINT_ANGLES, hd.HD_CURRENT_GIMBAL_ANGLES, hd.HD_CURRENT_TRANSFORM,
            hd.HD_CURRENT_JOINT_TORQUE, hd.HD_CURRENT_FORCE) == (0x2100, 0x2150, 0x2052, 0x2703, 0x2700)


def test_a_stalled_servo_callback_disables_force_output(emu, library, model):
    """On the emulation's real scheduler thread, a controller that blocks for 0.6 s: no frame completes, the main
    thread disables HD_FORCE_OUTPUT after stall_timeout and the loop stops (SafetyStop, a device error)."""
    import time

    emu.reset(virtual=False)
    emu.attach(EmulatedPremium(model, THETA0, playback=lambda t: THETA0))
    blocked = []

    def law(t, th, dth):
        if t >= 0.05 and not blocked:
            blocked.append(t)
            time.sleep(0.6)
        return model.fast.gravity(th)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(SafetyStop, match="no servo frame") as e:
            ServoLoop(OpenHapticsDevice(library=library, stall_timeout=0.2), law).run(1.0)
    assert e.value.reason == "device" and emu.lib.emu_force_output() == 0 and emu.lib.emu_running() == 0

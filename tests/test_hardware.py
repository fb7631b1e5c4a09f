"""phantom_pin.hardware without a device: the servo loop's safety and record on a scripted DAQ, the DAQ path against
the plant at 2 kHz, the simulated device, timing statistics, the record's CSV and the `run` command (sim backend).

The OpenHaptics path runs against the emulated libHD in tests/test_openhaptics.py.
"""

from __future__ import annotations

import math
import signal
import warnings

import numpy as np
import pytest
import servo_helpers

from phantom_description.actuation import load_actuation
from phantom_description.errors import SaturationWarning
from phantom_pin.control import GravityCompensation
from phantom_pin.device import ButterworthVelocityEstimator, Device, velocity_filter_coefficients
from phantom_pin.errors import CommandNotFiniteWarning, DeviceError, SafetyStop
from phantom_pin.hardware import (
    Backend,
    DAQDevice,
    PlantStepper,
    Reading,
    ServoLoop,
    SimulatedDevice,
    timing_statistics,
)

ACT = load_actuation()
# A scripted DAQ answers at once, so its periods are the machine's scheduling: overruns on a loaded machine are
# real but not these tests' subject (test_timing_warning_names_the_overruns is).
pytestmark = pytest.mark.filterwarnings("ignore::phantom_pin.errors.TimingWarning")


class ScriptedDAQ:
    """A DAQ whose counters follow a script counts(k) and that records every current written."""

    def __init__(self, counts=lambda k: (0, 0, 0)) -> None:
        self.counts, self.k, self.written = counts, 0, []

    def read(self):
        c = self.counts(self.k)
        self.k += 1
        return c

    def write(self, currents):
        self.written.append(np.array(currents, dtype=float))

    def device(self, **kw) -> DAQDevice:
        return DAQDevice(self.read, self.write, hardware_timed=True, **kw)


def constant(tau):
    tau = np.asarray(tau, dtype=float)
    return lambda t, theta, dtheta: tau


# -- ramp-in, clamps, currents ------------------------------------------------------------------------------------

def test_ramp_in_then_continuous_clamp_per_motor_recorded_and_warned():
    """The applied torque is the command times (1 - cos(pi t / T)) / 2 during the ramp (to 1e-15), then clipped
    per motor at r_i x the nominal motor torque (the data file's continuous limit), every clip recorded; the
    currents are tau / (r_i k_t) with the device's motor directions, and the run ends with one tick at zero."""
    daq = ScriptedDAQ()
    dev = Device(motor_direction=(1, -1, -1))
    cmd = np.array([0.1, -1.0, 0.2])  # joint 2 beyond its limit (0.32 N m), the others inside
    loop = ServoLoop(daq.device(device=dev), constant(cmd), rate=1000.0, ramp_time=0.2)
    with pytest.warns(SaturationWarning, match="continuous"):
        rec = loop.run(0.5)
    assert len(rec) == 501 and rec.completed and rec.times[-1] == 0.5
    k = np.arange(200)
    ramp = 0.5 * (1.0 - np.cos(np.pi * k / 200.0))
    limit = ACT.torque_limit("continuous")
    expected = np.clip(cmd[None, :] * ramp[:, None], -limit, limit)
    assert np.max(np.abs(rec.tau[:200] - expected)) < 1e-15
    assert np.allclose(rec.tau[200:500], np.clip(cmd, -limit, limit), rtol=0, atol=1e-15)
    assert rec.tau[200, 1] == -limit[1] and limit[1] == pytest.approx(11.2 * 28.6e-3, rel=1e-12)
    assert np.all(rec.tau[-1] == 0.0) and np.all(daq.written[-1] == 0.0)
    assert not rec.saturated[:, [0, 2]].any()
    first = int(np.flatnonzero(rec.saturated[:, 1])[0])
    assert abs(cmd[1]) * ramp[first] > limit[1] >= abs(cmd[1]) * ramp[first - 1]  # clipped from that tick on
    assert np.array_equal(rec.tau_command[:500], np.tile(cmd, (500, 1)))
    # currents written = recorded = direction x tau / (ratio k_t)
    currents = np.array(daq.written[:-1])  # the last: close() writes zero once more
    assert np.array_equal(currents, rec.currents) and np.all(daq.written[-1] == 0)
    assert np.allclose(rec.currents, dev.motor_direction * rec.tau / (ACT.ratio * ACT.torque_constant), rtol=1e-15)


def test_peak_limit_and_a_clamp_factory_with_a_winding_temperature_are_recorded():
    """limit='peak' clips at the stall torque; a clamp factory (how the heat model's thermal limit plugs in) is
    used as given and its winding_temperature is recorded at every tick and in the CSV."""
    daq = ScriptedDAQ()
    with pytest.warns(SaturationWarning, match="peak"):
        rec = ServoLoop(daq.device(), constant([3.0, 0.0, 0.0]), limit="peak", ramp_time=0.0).run(0.05)
    assert rec.tau[0, 0] == pytest.approx(13.3 * 0.129, rel=1e-12)

    class Thermal:
        def __init__(self, law):
            self.law, self.winding_temperature, self.last_saturated = law, np.full(3, 25.0), np.zeros(3, bool)

        def reset(self):
            self.winding_temperature = np.full(3, 25.0)

        def __call__(self, t, theta, dtheta):
            self.winding_temperature = self.winding_temperature + 0.01
            return self.law(t, theta, dtheta)

    rec = ServoLoop(ScriptedDAQ().device(), constant([0.01, 0, 0]), limit=Thermal).run(0.1)
    assert rec.winding_temperature.shape == (101, 3)
    assert np.allclose(rec.winding_temperature[:100, 0], 25.0 + 0.01 * np.arange(1, 101))
    assert "winding_temperature1" in rec.columns()


# -- watchdogs, NaN guard, errors: each stop commands zero first ---------------------------------------------------

def _velocity_of_a_jump(delta: float, dt: float) -> float:
    """The filtered backward difference's first output after a step of delta [rad] from rest: b0 delta."""
    b, _ = velocity_filter_coefficients(dt)
    return float(b[0]) * delta


@pytest.mark.parametrize("factor, trips", [(1.05, True), (0.95, False)])
def test_velocity_watchdog_trips_exactly_on_the_estimated_speed(factor, trips):
    """A counter jump at tick 100 gives the estimate b0 x jump (phantom_pin.device's filter, first order, 50 Hz):
    just above max_velocity the loop stops at that very tick with zero current written; just below it runs on."""
    q = ACT.encoder_quantum[1]
    vmax = 3.0
    n = math.ceil(factor * vmax / _velocity_of_a_jump(q, 1e-3))  # counts of the jump
    daq = ScriptedDAQ(lambda k: (0, n if k >= 100 else 0, 0))
    loop = ServoLoop(daq.device(), constant([0.0, 0.05, 0.0]), max_velocity=vmax)
    if not trips:
        rec = loop.run(0.2)
        assert rec.completed and rec.dtheta[100, 1] < vmax
        return
    with pytest.raises(SafetyStop, match="velocity watchdog: \\|dtheta2\\|") as e:
        loop.run(0.2)
    rec = e.value.record
    assert e.value.reason == "velocity" and rec.stop_reason == "velocity" and len(rec) == 101
    assert rec.dtheta[100, 1] == pytest.approx(_velocity_of_a_jump(n * q, 1e-3), rel=1e-12)
    # the stop tick writes zero (then close() once more); the tick before still drove the motor
    assert np.all(rec.tau[100] == 0.0) and np.all(daq.written[-2] == 0.0) and np.any(daq.written[-3] != 0.0)
    assert len(daq.written) == 102
    assert loop.record is rec


def test_workspace_watchdog_stops_outside_the_limits_and_refuses_to_start_outside():
    """theta beyond the data file's limit plus the margin stops the loop with zero current; a device that reads
    outside at the first sample never gets a torque."""
    q = ACT.encoder_quantum
    hi = np.radians(30.0) + 0.1  # theta3's upper limit + the default margin
    inside, outside = int(hi / q[2]) - 5, int(hi / q[2]) + 5
    daq = ScriptedDAQ(lambda k: (0, 0, outside if k >= 50 else inside))
    with pytest.raises(SafetyStop, match="workspace watchdog: theta3") as e:
        ServoLoop(daq.device(), constant([0.0, 0.0, 0.01]), max_velocity=None).run(0.2)
    assert e.value.reason == "workspace" and len(e.value.record) == 51 and np.all(daq.written[-2] == 0)
    assert np.any(daq.written[-3] != 0)
    daq = ScriptedDAQ(lambda k: (0, 0, outside))
    with pytest.raises(SafetyStop):
        ServoLoop(daq.device(), constant([0.0, 0.0, 0.01])).run(0.2)
    assert len(daq.written) >= 1 and all(np.all(w == 0) for w in daq.written)
    # the parallelogram: theta3 - theta2 = 63 deg beyond 55 deg + margin, each angle inside its own range
    n2, n3 = round(-0.5 / q[1]), round(0.6 / q[2])
    with pytest.raises(SafetyStop, match="theta2 - theta3 = -1.1"):
        ServoLoop(ScriptedDAQ(lambda k: (0, n2, n3)).device(), constant([0, 0, 0])).run(0.1)
    assert ServoLoop(ScriptedDAQ(lambda k: (0, 0, outside)).device(), constant([0, 0, 0]), workspace=False,
                     max_velocity=None).run(0.05).completed


class NaNAt(Backend):
    """A backend reading theta = 0 that reports NaN from tick ``k``; it records what it applied."""

    name = "nan"
    realtime = False

    def __init__(self, k):
        super().__init__()
        self.k, self.applied = k, []

    def open(self, rate):
        pass

    def serve(self, tick):
        i = 0
        while True:
            theta = np.full(3, np.nan) if i >= self.k else np.zeros(3)
            tau, stop = tick(Reading(theta))
            self.applied.append(np.array(tau))
            i += 1
            if stop:
                return

    def close(self):
        self.applied.append(np.zeros(3))


def test_nan_guard_on_the_reading_and_on_the_command():
    b = NaNAt(30)
    with pytest.raises(SafetyStop, match="non-finite reading") as e:
        ServoLoop(b, constant([0.0, 0.02, 0.0])).run(0.1)
    assert e.value.reason == "nan" and len(e.value.record) == 31 and np.all(b.applied[-2] == 0)
    daq = ScriptedDAQ()
    law = lambda t, th, dth: np.array([0.0, np.nan if t >= 0.05 else 0.01, 0.0])  # noqa: E731
    with pytest.raises(SafetyStop, match="non-finite torque") as e, \
            pytest.warns(CommandNotFiniteWarning, match=r"t = 0.05 s: zero torque applied on joint\(s\) \['theta2'\]"):
        ServoLoop(daq.device(), law).run(0.1)  # the clamp zeroes the NaN (and warns), the guard stops the loop
    assert len(e.value.record) == 51 and np.all(daq.written[-2] == 0) and np.isnan(e.value.record.tau_command[50, 1])


def test_a_failing_controller_stops_with_zero_and_its_error_is_raised():
    daq = ScriptedDAQ()

    def law(t, theta, dtheta):
        if t >= 0.03:
            raise ZeroDivisionError("a bug in the controller")
        return np.array([0.01, 0.0, 0.0])

    loop = ServoLoop(daq.device(), law)
    with pytest.raises(ZeroDivisionError) as e:
        loop.run(0.1)
    assert any("zero torque" in n for n in e.value.__notes__)
    assert loop.record.stop_reason == "controller" and len(loop.record) == 31 and np.all(daq.written[-2] == 0)


def test_daq_failures_stop_the_loop_with_zero_currents():
    daq = ScriptedDAQ()

    def read():
        if daq.k >= 40:
            raise OSError("encoder board unplugged")
        return daq.read()

    with pytest.raises(SafetyStop, match="encoder board unplugged") as e:
        ServoLoop(DAQDevice(read, daq.write, hardware_timed=True), constant([0.01, 0, 0])).run(0.1)
    assert e.value.reason == "device" and isinstance(e.value.__cause__, DeviceError)
    assert np.all(daq.written[-1] == 0) and len(e.value.record) == 40
    # counts that are not integers are a failed read, not a number to use
    daq = ScriptedDAQ(lambda k: (0.5, 0, 0))
    with pytest.raises(SafetyStop, match="integral"):
        ServoLoop(daq.device(), constant([0, 0, 0])).run(0.01)


def test_ctrl_c_stops_cleanly_with_zero_torque_first(model):
    """SIGINT during the run: the next tick commands zero, the plant receives zero, the loop returns through
    KeyboardInterrupt with the record kept, and the previous SIGINT handler is back."""
    previous = signal.getsignal(signal.SIGINT)
    sim = SimulatedDevice(model, (0.1, 0.2, 0.25))
    sent = []
    law = servo_helpers.gravity_law_interrupted_at(model, 0.05, sent)

    loop = ServoLoop(sim, law)
    with pytest.raises(KeyboardInterrupt):
        loop.run(0.5)
    rec = loop.record
    assert rec.stop_reason == "interrupt" and 51 <= len(rec) <= 53
    assert np.all(rec.tau[-1] == 0.0) and np.all(sim.applied_tau[-1] == 0.0) and np.any(sim.applied_tau[-2] != 0)
    assert signal.getsignal(signal.SIGINT) is previous


# -- the DAQ path against the plant (mahilab's rig at 2 kHz) -------------------------------------------------------

def test_daq_path_holds_the_plant_at_2khz_with_mahilab_wiring(model):
    """The rig of mahilab/Phantom: counters with directions (-1, -1, -1) and an offset, motors (+1, -1, -1), 2 kHz.
    Velocity through their 2nd-order 50 Hz Butterworth. The plant is the model (smooth friction) read through its
    counters and driven by the currents written; gravity
    compensation holds it: after the hand lets go (end of the ramp-in) the tool drifts less than 1 mm in 1 s
    (measured ~0.005 mm: the plant equals the model but for the encoder's quantisation and the zero-order hold).
    The currents written are exactly direction x tau / (r k_t)."""
    dev = Device(offset=(0.02, -0.01, 0.03), encoder_direction=(-1, -1, -1), motor_direction=(1, -1, -1))
    theta0 = np.array([0.1, 0.2, 0.25])
    hand = servo_helpers.holding_hand(model, theta0)
    plant = PlantStepper(model, theta0, np.zeros(3), 1 / 2000, tool_force=hand)
    written, truth = [], []

    def read_counts():
        truth.append(plant.theta.copy())
        return dev.theta_to_counts(plant.theta)

    def write_currents(currents):
        written.append(np.array(currents))
        plant.step(dev.current_to_torque(currents))

    loop = ServoLoop(DAQDevice(read_counts, write_currents, dev, hardware_timed=True), GravityCompensation(model),
                     rate=2000.0, velocity_estimator=ButterworthVelocityEstimator(1 / 2000))
    rec = loop.run(1.5)
    assert rec.completed and len(rec) == 3001
    assert np.max(np.abs(rec.theta - np.array(truth))) <= 0.5 * ACT.encoder_quantum.max() + 1e-15
    p = np.array([model.tool_point(t) for t in truth[1000:]])
    drift = np.max(np.linalg.norm(p - p[0], axis=1))
    assert drift < 1e-3, drift
    assert np.array_equal(np.array(written[:-1]), rec.currents)  # the last: close() writes zero once more
    assert np.allclose(rec.tau[1000:3000], [model.fast.gravity(t) for t in rec.theta[1000:3000]], rtol=0, atol=1e-15)


# -- the simulated device, timing, the record ----------------------------------------------------------------------

def test_simulated_device_in_real_time_keeps_its_deadlines_and_reports_timing(model):
    """Real time: a tick never starts before its deadline (the pacer's guarantee: wall_time >= k T), and the summary
    carries the period jitter; the figures themselves depend on the machine and are not asserted."""
    sim = SimulatedDevice(model, (0.0, 0.0, 0.0), realtime=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a loaded machine overruns (TimingWarning)
        rec = ServoLoop(sim, GravityCompensation(model)).run(0.2)
    assert rec.completed and rec.realtime and len(rec) == 201
    assert np.all(np.diff(rec.wall_time) > 0.0)  # when each tick started, after its device read: in order
    s = rec.summary()
    assert {"jitter_p50_us", "jitter_p99_us", "jitter_p999_us", "overruns", "compute_p50_us"} <= set(s)
    assert 0 <= s["overruns"] <= 200


def test_pacer_never_returns_before_a_deadline():
    """The pacer's guarantee: its k-th return is at or after t0 + k T (a missed period restarts the grid later, never
    earlier), whatever else the machine does."""
    import time

    from phantom_pin.hardware import Pacer

    pacer = Pacer(1000.0)
    times = []
    for _ in range(200):
        now = pacer.wait()
        deadline = pacer._t0 + (pacer._k - 1) * pacer.period  # the deadline this return was for (its own grid)
        assert now >= deadline, (len(times), now - deadline)
        times.append(now)
    assert np.all(np.diff(times) > 0.0)
    assert times[-1] <= time.perf_counter()


def test_timing_warning_names_the_overruns():
    """A device that stalls 3 ms every 10th tick overruns (a period > 1.5 T for sure): the run warns, counting them."""
    import time

    from phantom_pin.errors import TimingWarning

    daq = ScriptedDAQ()

    def read():
        if daq.k % 10 == 5:
            time.sleep(0.003)
        return daq.read()

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rec = ServoLoop(DAQDevice(read, daq.write, hardware_timed=True), constant([0, 0, 0])).run(0.05)
    timing = [w for w in caught if issubclass(w.category, TimingWarning)]
    assert len(timing) == 1 and rec.timing().overruns >= 5
    assert f"overran {rec.timing().overruns} of 50 periods" in str(timing[0].message)


def test_timing_statistics_of_known_periods():
    """Periods 1, 1, 1, 1.2, 0.9, 2.0 ms at 1 kHz: |jitter| (0, 0, 0, 0.2, 0.1, 1.0) ms; one overrun (> 1.5 ms)."""
    periods = np.array([1.0, 1.0, 1.0, 1.2, 0.9, 2.0]) * 1e-3
    t = np.concatenate([[0.0], np.cumsum(periods)])
    s = timing_statistics(t, np.full(t.size, 5e-5), 1000.0)
    dev = np.abs(periods - 1e-3)
    assert s.overruns == 1 and s.longest_period == pytest.approx(2e-3)
    assert s.jitter[50.0] == pytest.approx(np.percentile(dev, 50)) and s.max_jitter == pytest.approx(1e-3)
    assert s.mean_period == pytest.approx(periods.mean()) and s.compute[99.0] == pytest.approx(5e-5)


def test_record_csv_is_an_identification_input(tmp_path, model):
    from phantom_pin.identification.files import load_identification_csv

    sim = SimulatedDevice(model, (0.1, 0.2, 0.25), gimbal=lambda t: (t, -t, 0.5))
    rec = ServoLoop(sim, GravityCompensation(model)).run(0.05)
    assert np.allclose(rec.gimbal[:, 0], rec.times) and rec.gimbal.shape == (51, 3)
    path = rec.to_csv(tmp_path / "run.csv")
    times, theta, tau = load_identification_csv(path)
    assert np.array_equal(times, rec.times) and np.array_equal(theta, rec.theta) and np.array_equal(tau, rec.tau)
    header = path.read_text().splitlines()[0].split(",")
    assert header == list(rec.columns()) and "gimbal1" in header and "current3" in header


def test_servo_loop_refuses_bad_arguments(model):
    daq = ScriptedDAQ().device()
    with pytest.raises(TypeError, match="backend"):
        ServoLoop("sim", constant([0, 0, 0]))
    with pytest.raises(TypeError, match="controller"):
        ServoLoop(daq, 3.0)
    with pytest.raises(ValueError, match="rate"):
        ServoLoop(daq, constant([0, 0, 0]), rate=0.0)
    with pytest.raises(ValueError, match="limit"):
        ServoLoop(daq, constant([0, 0, 0]), limit="bogus")
    with pytest.raises(ValueError, match="max_velocity"):
        ServoLoop(daq, constant([0, 0, 0]), max_velocity=-1.0)
    with pytest.raises(ValueError, match="workspace"):
        ServoLoop(daq, constant([0, 0, 0]), workspace=[[0, 1]])
    with pytest.raises(ValueError, match="MAX_TICKS"):
        ServoLoop(daq, constant([0, 0, 0])).run(1e4)
    with pytest.raises(ValueError, match="duration"):
        ServoLoop(daq, constant([0, 0, 0])).run(-1.0)
    with pytest.raises(ValueError, match="shape \\(3,\\)"):
        ServoLoop(ScriptedDAQ().device(), lambda t, th, dth: np.zeros(2)).run(0.01)
    with pytest.raises(TypeError, match="read_counts"):
        DAQDevice(None, print)


# -- the command line ------------------------------------------------------------------------------------------------

def test_cli_run_sim_wall_and_gravity(tmp_path, capsys):
    """`phantom-description run --backend sim`: a wall (the scripted hand pushes 1 N down onto the 1000 N/m floor:
    1 mm penetration), and gravity compensation in real time; both exit 0 and write their CSV."""
    from phantom_pin.cli import main
    from phantom_pin.identification.files import load_identification_csv

    csv = tmp_path / "wall.csv"
    assert main(["run", "--backend", "sim", "--controller", "wall", "--duration", "1.8", "--fast",
                 "--csv", str(csv)]) == 0
    out = capsys.readouterr().out
    depth = float(out.split("max penetration ")[1].split(" mm")[0])
    # 1 N / 1000 N/m at rest (the damped press does not overshoot), to the encoder's ~30 um at the tool
    assert 0.97 < depth < 1.06, out
    assert load_identification_csv(csv)[0].size == 1801
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["run", "--backend", "sim", "--controller", "gravity", "--duration", "0.2"]) == 0
    assert "period jitter" in capsys.readouterr().out


def test_cli_run_refuses_bad_input(tmp_path, capsys):
    from phantom_pin.cli import main

    assert main(["run", "--backend", "sim", "--library", "libHD.so", "--duration", "0.1"]) == 2
    assert "--library" in capsys.readouterr().err
    assert main(["run", "--backend", "sim", "--duration", "-1"]) == 2
    assert main(["run", "--backend", "openhaptics", "--library", str(tmp_path / "none.so"), "--duration", "0.1"]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["run", "--backend", "sim", "--duration", "0.1", "--csv", str(tmp_path / "no" / "x.csv")]) == 2


def test_gravity_hold_is_informative_only_where_gravity_beats_friction(model):
    """The Premium is nearly balanced: at THETA0 gravity is below Table 2's Coulomb friction on every joint, so an arm
    whose friction sticks holds even uncompensated and the check says it was uninformative. At GRAVITY_POSE
    (theta3 = 0.42 rad, N3 = -0.030 N m against 0.0248 N m) a sticking plant falls without compensation (into
    theta3's stop, > 1 mm) and holds with it (< 1 mm)."""
    from phantom_pin.friction import Stiction
    from phantom_pin.hardware import check_gravity_hold
    from phantom_pin.hardware.calibration import GRAVITY_POSE

    c = np.array(model.friction_model.coulomb)
    assert np.all(np.abs(model.gravity((0.1, 0.2, 0.25))) < c)
    assert abs(model.gravity(GRAVITY_POSE)[2]) > c[2] and np.all(np.abs(model.gravity(GRAVITY_POSE))[:2] < c[:2])
    stick = Stiction.from_friction(model.friction_model, static_ratio=1.0)
    results = {}
    for name, law in (("none", lambda t, th, dth: np.zeros(3)), ("gravity", GravityCompensation(model))):
        hand = servo_helpers.holding_hand(model, GRAVITY_POSE)
        sim = SimulatedDevice(model, GRAVITY_POSE, tool_force=hand, friction=stick, method="semi_implicit_euler")
        results[name] = check_gravity_hold(sim, law, hold=0.7, release_at=0.5, workspace=False)
    assert results["none"].drift > 5e-3 and not results["none"].passed
    assert results["gravity"].passed and results["gravity"].informative, results["gravity"].summary()
    assert model.limits == "raise"  # the plant pressed into theta3's stop; the model's policy is back


def test_a_hard_push_onto_a_wall_saturates_and_trips_the_velocity_watchdog(model):
    """The finding of docs/hardware.md's checklist: a 1 N step push (no hand damping) from 10 mm above a 1000 N/m
    floor hits it hard enough to clip the continuous limit on motors 2 and 3 and spin theta3 past the default
    8 rad/s: the loop stops with zero torque instead of rendering the wall."""
    from phantom_pin.hardware.cli import SIM_START, FloorBelowStart

    p0 = model.tool_point(SIM_START)

    def hand(t, th, dth):
        if t < 0.5:
            p, Jp = model.fast.tool_point_jacobian(th)
            return -300.0 * (p - p0) - 3.0 * (Jp @ dth)
        return np.array([0.0, -1.0, 0.0]) if t >= 1.0 else np.zeros(3)

    floor = FloorBelowStart(model)
    sim = SimulatedDevice(model, SIM_START, tool_force=hand)
    with pytest.raises(SafetyStop, match="velocity watchdog: \\|dtheta3\\|") as e:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ServoLoop(sim, GravityCompensation(model) + floor).run(1.6)
    rec = e.value.record
    assert rec.saturated[:, 1].any() and rec.saturated[:, 2].any() and np.all(sim.applied_tau[-1] == 0)
    depth = floor.wall.point[1] - rec.tool_point()[:, 1]
    assert depth.max() > 5e-3  # the clipped wall gives way: far beyond the 1 mm it holds under a gentle press


def test_butterworth_velocity_is_scipys_filter_and_lags_by_its_delay():
    """The streaming 2nd-order 50 Hz Butterworth on the backward difference equals scipy's lfilter of the same
    design on the whole record (1e-12), and a 2 Hz sine's estimate is the true velocity delayed by ``delay``
    (4.74 ms at 2 kHz): the best-fit delay agrees to 2 %, and with it the error is under 0.5 % of the amplitude."""
    from scipy.signal import butter, lfilter

    dt = 5e-4
    est = ButterworthVelocityEstimator(dt)
    assert est.delay == pytest.approx(4.74e-3, abs=1e-5)
    t = np.arange(8000) * dt
    w = 2 * np.pi * 2.0
    theta = np.stack([0.3 * np.sin(w * t), 0.2 * np.cos(w * t), 0.1 * np.sin(w * t + 1)], -1)
    v = np.array([est.update(x) for x in theta])
    b, a = butter(2, 50.0, fs=1 / dt)
    x = np.vstack([np.zeros((1, 3)), np.diff(theta, axis=0) / dt])
    assert np.max(np.abs(v - lfilter(b, a, x, axis=0))) < 1e-12
    late = slice(4000, None)  # the start-up transient gone
    delays = np.linspace(0.0, 1e-2, 1001)
    err = [np.max(np.abs(v[late, 0] - 0.3 * w * np.cos(w * (t[late] - d)))) for d in delays]
    assert delays[int(np.argmin(err))] == pytest.approx(est.delay, rel=0.02)
    assert min(err) < 0.005 * 0.3 * w


def test_the_loop_warms_the_controllers_models_up_before_the_device_opens(model):
    """Their first call compiles (numba, about a second): the loop makes it before opening the backend, once per
    model of the controller's terms, and never calls the controller itself (it may hold state)."""
    calls = []

    class Fast:
        def __getattr__(self, name):
            return lambda *a, **k: calls.append(name)

    class Model:
        theta_limits, parallelogram_limits, fast = model.theta_limits, model.parallelogram_limits, Fast()

    class Law:
        model = Model()

        def __call__(self, t, theta, dtheta):
            calls.append("controller")
            return np.zeros(3)

    class Opening(ScriptedDAQ):
        def device(self):
            d = DAQDevice(self.read, self.write, hardware_timed=True)
            opened = d.open

            def open_(rate):
                calls.append("open")
                opened(rate)

            d.open = open_
            return d

    ServoLoop(Opening().device(), Law()).run(0.002)
    assert calls[: calls.index("open")] == ["gravity", "tool_point_jacobian", "mass_matrix", "nonlinear_effects",
                                             "friction"]
    assert calls.count("controller") == 2 and calls.index("controller") > calls.index("open")


def test_thermal_clamp_in_the_servo_loop_and_the_cli(tmp_path, capsys):
    """limit='thermal' (the heat issue's model) clamps the servo loop: the windings warm from the 25 degC ambient
    as the run draws current, never above their maximum, and the CSV carries their temperatures."""
    import phantom_pin
    from phantom_pin.cli import main
    from phantom_pin.hardware import ServoLoop, SimulatedDevice

    model = phantom_pin.load()
    loop = ServoLoop(SimulatedDevice(model, (0.1, 0.2, 0.25)), phantom_pin.GravityCompensation(model), limit="thermal")
    loop.run(0.3)
    T = loop.clamp.winding_temperature
    # gravity's torques (none on theta1) warm windings 2 and 3 by tens of microkelvins in 0.3 s: never above 26 degC
    assert T[0] == 25.0 and np.all(T[1:] > 25.0) and np.all(T < 26.0), T
    csv = tmp_path / "hot.csv"
    assert main(["run", "--backend", "sim", "--controller", "gravity", "--duration", "0.3", "--fast",
                 "--limit", "thermal", "--csv", str(csv)]) == 0
    header = csv.read_text().split("\n", 1)[0].split(",")
    assert header[-5:-2] == ["winding_temperature1", "winding_temperature2", "winding_temperature3"], header

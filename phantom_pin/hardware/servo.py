"""The servo loop of a real (or simulated) Premium 1.5: any controller on any backend at a fixed rate, with safety.

``ServoLoop(backend, controller, rate=1000.0).run(duration)`` runs ``controller(t, theta, dtheta) -> tau`` [N m
on theta] (any of phantom_pin.control, or a function) on a backend (:class:`SimulatedDevice`,
:class:`OpenHapticsDevice`, :class:`DAQDevice`) once per period 1 / rate and returns the run's
:class:`ServoRecord`. Each tick (docs/hardware.md):

1. the reading: theta [rad] (the backend's calibration, theta3 absolute), the stylus gimbal if any;
2. **NaN guard**: a non-finite reading stops the loop;
3. dtheta: the backend's, or the first-order filtered backward difference of phantom_pin.device
   (:class:`VelocityEstimator` at the loop's rate, cut-off ``velocity_cutoff``, 50 Hz: delay 3.2 ms at 1 kHz);
4. **watchdogs**: workspace (theta beyond the data file's joint or parallelogram limits widened by
   ``workspace_margin``) and velocity (any |dtheta_i| > ``max_velocity``): the loop stops;
5. the controller's command at t = k / rate (its own time base: ticks, not the wall clock); a non-finite command
   stops the loop (NaN guard), an exception in it stops the loop and is raised after;
6. **ramp-in**: the command times r(t) = (1 - cos(pi t / ramp_time)) / 2 for t < ``ramp_time`` (0.5 s), then 1:
   torque and its rate start at zero, as OpenHaptics' own force ramping does;
7. **clamps** per motor (``limit``): 'continuous' (default: the data file's nominal torque through each
   capstan, safe indefinitely) or 'peak' (stall torque), by :class:`phantom_pin.control.MotorSaturation`; every
   clip recorded (``ServoRecord.saturated``) and warned once after the run;
8. the backend applies the torque for one period.

Stopping: any stop (watchdog, NaN, a device error of the backend, Ctrl-C) makes that tick command **zero
torque**, which the backend applies before anything else; then the backend is closed (zero torque again) and
:meth:`ServoLoop.run` raises :class:`phantom_pin.errors.SafetyStop` (watchdogs, NaN, device errors) carrying the
record, re-raises the controller's exception, or re-raises KeyboardInterrupt (Ctrl-C: the first one stops the
loop cleanly; ``loop.record`` keeps the run). A completed run ends with one more tick commanding zero.

The thermal limit of the heat model is ``limit='thermal'`` (phantom_pin.thermal through MotorSaturation: the
peak while the modelled windings are cool, from cold); a kind string is passed to MotorSaturation as it is, or
``limit`` may be a function ``clamp(law)`` returning
the clamp to use (e.g. ``lambda law: MotorSaturation(law, limit='thermal', ...)``); a clamp with a
``winding_temperature`` attribute has it recorded at every tick.
"""

from __future__ import annotations

import gc
import io
import math
import signal
import threading
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from phantom_description.checks import as_nonnegative_float, as_per_joint, as_positive_float, as_torque_command
from phantom_description.errors import SaturationWarning
from phantom_description.files import atomic_write_text, check_output_path

from ..control import MotorSaturation, controller_name
from ..device import DEFAULT_VELOCITY_CUTOFF, VelocityEstimator
from ..errors import DeviceError, SafetyStop, TimingWarning
from .backend import Backend, Reading
from .timing import TimingStatistics, timing_statistics

_F64 = np.dtype(float)

__all__ = ["ServoLoop", "ServoRecord", "DEFAULT_MAX_VELOCITY", "DEFAULT_WORKSPACE_MARGIN", "DEFAULT_RAMP_TIME",
           "MAX_TICKS", "STOP_REASONS"]

#: Velocity watchdog [rad/s per joint]: 8 rad/s is 1.7 m/s at the tool on the upper arm's lever l1 = 0.215 m,
#: beyond deliberate hand motion (below about 1 m/s) and reached within a few centimetres by a runaway at the
#: peak torque. A first run should set it lower (docs/hardware.md, the safety checklist).
DEFAULT_MAX_VELOCITY = 8.0
#: Workspace watchdog margin [rad] beyond the data file's joint and parallelogram limits (which are estimates:
#: docs/limits.md).
DEFAULT_WORKSPACE_MARGIN = 0.1
#: Torque ramp-in [s] at the start of a run.
DEFAULT_RAMP_TIME = 0.5
#: Most ticks of one run (1000 s at 1 kHz; a record holds about 40 floats per tick, 320 MB).
MAX_TICKS = 1_000_000
#: The kinds of stop a record can name (``ServoRecord.stop_reason``); None: the run completed.
STOP_REASONS = ("nan", "workspace", "velocity", "device", "controller", "interrupt")

_CSV_BASE = ("time", "theta1", "theta2", "theta3", "dtheta1", "dtheta2", "dtheta3", "tau1", "tau2", "tau3",
             "current1", "current2", "current3", "tau_command1", "tau_command2", "tau_command3")


@dataclass
class ServoRecord:
    """The sampled run of a :class:`ServoLoop`, one row per tick (k = 0..n-1, the last commanding zero).

    ``times`` (n,) [s] = k / rate (the loop's clock); ``theta`` (n, 3) [rad] as read; ``dtheta`` (n, 3) [rad/s]
    as the loop estimated it; ``tau`` (n, 3) [N m on theta] applied (ramped and clamped); ``currents`` (n, 3) [A]
    the motor currents of ``tau`` (phantom_pin.device); ``tau_command`` (n, 3) [N m] the controller's command;
    ``saturated`` (n, 3) bool: clipped by the clamp; ``gimbal`` (n, 3) [rad] or None; ``wall_time`` (n,) [s] since
    the first tick (time.perf_counter when each tick started); ``compute_time`` (n,) [s] each tick's own duration;
    ``raw`` the backend's own values by name (OpenHaptics: ``joint_angles`` (n, 3) [rad], ``transform`` (n, 4, 4),
    translation in m); ``winding_temperature`` (n, 3) [deg C] if the clamp models it, else None.
    ``stop_reason`` None (completed) or one of :data:`STOP_REASONS`, with ``stop_message``.
    """

    times: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    tau: np.ndarray
    currents: np.ndarray
    tau_command: np.ndarray
    saturated: np.ndarray
    wall_time: np.ndarray
    compute_time: np.ndarray
    rate: float
    backend: str
    realtime: bool
    gimbal: np.ndarray | None = None
    raw: dict = field(default_factory=dict)
    winding_temperature: np.ndarray | None = None
    stop_reason: str | None = None
    stop_message: str = ""

    @property
    def completed(self) -> bool:
        """Whether the run reached its duration (no stop)."""
        return self.stop_reason is None

    def __len__(self) -> int:
        return int(self.times.size)

    def timing(self) -> TimingStatistics:
        """Period jitter, overruns and compute time of the ticks (phantom_pin.hardware.timing); the periods mean
        something only when the backend is ``realtime``."""
        return timing_statistics(self.wall_time, self.compute_time, self.rate)

    def tool_point(self) -> np.ndarray:
        """The tool point in {s} [m] (n, 3) of the read theta (eq. 4, the closed form's lengths)."""
        from .. import closed_form as cf

        return cf.forward_kinematics(self.theta)[..., :3, 3]

    def summary(self) -> dict:
        """The run in numbers: samples, duration [s], completed, stop; timing (jitter percentiles and overruns
        when realtime, compute time always) [us]; max |tau| [N m] and clipped samples per joint; max |dtheta|
        [rad/s]; tool travel [m] (largest distance of the tool point from where it started)."""
        out: dict = {"backend": self.backend, "rate": self.rate, "samples": len(self),
                     "duration": float(self.times[-1]) if len(self) else 0.0, "completed": self.completed,
                     "stop_reason": self.stop_reason, "stop_message": self.stop_message, "realtime": self.realtime}
        stats = self.timing().as_dict("us")
        if not self.realtime:
            stats = {k: v for k, v in stats.items() if k.startswith(("compute", "max_compute"))}
        out.update({f"{k}_us" if k != "overruns" else k: v for k, v in stats.items()})
        if len(self):
            p = self.tool_point()
            out["max_abs_tau"] = np.max(np.abs(self.tau), axis=0).tolist()
            out["saturated_samples"] = np.count_nonzero(self.saturated, axis=0).tolist()
            out["max_speed"] = np.max(np.abs(self.dtheta), axis=0).tolist()
            out["tool_travel"] = float(np.max(np.linalg.norm(p - p[0], axis=1)))
        return out

    def columns(self) -> tuple[str, ...]:
        """The CSV's columns: time, theta1..3, dtheta1..3, tau1..3, current1..3, tau_command1..3, then gimbal1..3
        (with a gimbal), winding_temperature1..3 (with a thermal clamp), wall_time, compute_time."""
        cols = list(_CSV_BASE)
        if self.gimbal is not None:
            cols += ["gimbal1", "gimbal2", "gimbal3"]
        if self.winding_temperature is not None:
            cols += ["winding_temperature1", "winding_temperature2", "winding_temperature3"]
        return tuple(cols + ["wall_time", "compute_time"])

    def to_csv(self, path) -> Path:
        """Write the record as CSV (:meth:`columns`, SI units, one row per tick), atomically. The file is also a
        measurement CSV of ``phantom-description identify`` (time, theta, tau or current columns)."""
        path = check_output_path(path)
        parts = [self.times[:, None], self.theta, self.dtheta, self.tau, self.currents, self.tau_command]
        if self.gimbal is not None:
            parts.append(self.gimbal)
        if self.winding_temperature is not None:
            parts.append(self.winding_temperature)
        parts += [self.wall_time[:, None], self.compute_time[:, None]]
        buf = io.StringIO()
        buf.write(",".join(self.columns()) + "\n")
        if len(self):
            np.savetxt(buf, np.hstack(parts), delimiter=",", fmt="%.17g")
        return atomic_write_text(path, buf.getvalue())


class _Ramped:
    """The controller's command (checked, kept in ``command``) times the ramp-in factor."""

    def __init__(self, controller, ramp_time: float) -> None:
        self.controller = controller
        self.model = getattr(controller, "model", None)
        self.ramp_time = ramp_time
        self.command = np.zeros(3)

    def factor(self, t: float) -> float:
        T = self.ramp_time
        return 1.0 if t >= T else 0.5 * (1.0 - math.cos(math.pi * t / T))

    def __call__(self, t, theta, dtheta):
        c = self.controller
        cmd = c(t, theta, dtheta)
        if type(cmd) is not np.ndarray or cmd.dtype != _F64 or cmd.shape != (3,):  # booleans, complex, ...: refused
            cmd = as_torque_command(cmd, f"the controller {controller_name(c)} at t = {float(t):.6g} s")
        self.command = cmd
        # a non-finite command passes here; the clamp (a Saturation) zeroes it and warns, the tick's NaN guard stops
        return cmd * self.factor(t)


class ServoLoop:
    """``controller`` on ``backend`` at ``rate`` [Hz] with the safety of the module docstring.

    ``backend``: a :class:`phantom_pin.hardware.Backend` (SimulatedDevice, OpenHapticsDevice, DAQDevice).
    ``controller``: ``tau(t, theta, dtheta)`` [N m on theta] (phantom_pin.control or any function; its ``model``,
    if it has one, gives the workspace limits). ``rate`` [Hz]: the period of every backend (OpenHaptics' scheduler
    is set to it; the Premium's PCI/EPP interface supports 500, 1000 and 2000 Hz). Keywords:
    ``limit`` 'continuous' (default) | 'peak' | 'thermal' | another MotorSaturation kind | ``clamp(law)``; ``ramp_time`` [s]
    (0: none); ``max_velocity`` [rad/s] per joint (scalar or (3,); None: no velocity watchdog); ``workspace``
    True (the limits, widened by ``workspace_margin`` [rad]), False (none) or bounds (3, 2) [rad] used as given;
    ``velocity_cutoff`` [Hz] of the velocity estimate (``velocity_estimator=`` any object with ``reset()`` and
    ``update(theta) -> dtheta`` replaces it, e.g. a 2nd-order Butterworth as mahilab's rig uses); ``disable_gc``:
    Python's garbage collector off during the run (default False; True removes its pauses from the jitter).
    Before opening the backend the loop calls the fast faces of the controllers' models once (their first call
    compiles, about a second with numba); a controller that compiles other code should be called once first.
    After :meth:`run` (returned or raised) ``record`` holds the last run.
    """

    def __init__(self, backend: Backend, controller, rate: float = 1000.0, *, limit="continuous",
                 ramp_time: float = DEFAULT_RAMP_TIME, max_velocity=DEFAULT_MAX_VELOCITY, workspace=True,
                 workspace_margin: float = DEFAULT_WORKSPACE_MARGIN, velocity_cutoff: float = DEFAULT_VELOCITY_CUTOFF,
                 velocity_estimator=None, disable_gc: bool = False) -> None:
        if not isinstance(backend, Backend):
            raise TypeError(f"backend must be a phantom_pin.hardware backend (SimulatedDevice, OpenHapticsDevice, "
                            f"DAQDevice), got {type(backend).__name__}")
        if not callable(controller):
            raise TypeError(f"controller must be callable (t, theta, dtheta) -> tau [N m], got {type(controller).__name__}")
        self.backend = backend
        self.controller = controller
        self.rate = as_positive_float(rate, "rate", "Hz", maximum=20000.0)
        self.ramp_time = as_nonnegative_float(ramp_time, "ramp_time", unit="s")
        self.max_velocity = None if max_velocity is None else as_per_joint(max_velocity, "max_velocity", "rad/s")
        if self.max_velocity is not None and np.any(self.max_velocity <= 0.0):
            raise ValueError(f"max_velocity must be positive [rad/s] (or None: no watchdog), got {max_velocity!r}")
        margin = as_nonnegative_float(workspace_margin, "workspace_margin", unit="rad")
        self.workspace = self._workspace(workspace, margin)
        if velocity_estimator is None:
            velocity_estimator = VelocityEstimator(1.0 / self.rate, velocity_cutoff)
        elif not (callable(getattr(velocity_estimator, "update", None)) and callable(getattr(velocity_estimator,
                                                                                          "reset", None))):
            raise TypeError("velocity_estimator must have update(theta) -> dtheta and reset(), got "
                            f"{type(velocity_estimator).__name__}")
        self.velocity = velocity_estimator
        self._law = _Ramped(controller, self.ramp_time)
        act = backend.device.actuation
        if callable(limit):
            self.clamp = limit(self._law)
            if not callable(self.clamp):
                raise TypeError(f"limit(law) must return a callable clamp, got {type(self.clamp).__name__}")
        else:
            self.clamp = MotorSaturation(self._law, limit=limit, actuation=act, warn=False)
        self.limit = limit
        self.disable_gc = bool(disable_gc)
        d = backend.device
        self._amp = np.array(d.motor_direction) / np.array(d.torque_per_ampere)
        self.record: ServoRecord | None = None

    def _workspace(self, workspace, margin: float):
        if workspace is False or workspace is None:
            return None
        if workspace is True:
            model = getattr(self.controller, "model", None)
            if model is not None and hasattr(model, "theta_limits"):
                lim, plim = np.array(model.theta_limits), np.array(model.parallelogram_limits)
            else:
                from phantom_description.device_data import load_device_data

                data = load_device_data()
                lim, plim = np.array(data.theta_limits), np.array(data.parallelogram_limits)
            return lim[:, 0] - margin, lim[:, 1] + margin, plim[0] - margin, plim[1] + margin
        a = np.asarray(workspace, dtype=float)
        if a.shape != (3, 2) or not np.all(np.isfinite(a)) or np.any(a[:, 0] >= a[:, 1]):
            raise ValueError(f"workspace must be True, False or finite bounds (3, 2) [rad] with lower < upper, "
                             f"got {workspace!r}")
        return a[:, 0], a[:, 1], -math.inf, math.inf  # the user's own bounds, as given

    # -- the run -----------------------------------------------------------------------------------------------------
    def run(self, duration: float) -> ServoRecord:
        """Run for ``duration`` [s] (round(duration x rate) controlled ticks, then one commanding zero); return the
        record, or raise as the module docstring says (the record then in ``self.record``)."""
        duration = as_positive_float(duration, "duration", "s")
        n = int(round(duration * self.rate))
        if n < 1 or n > MAX_TICKS:
            raise ValueError(f"duration x rate = {duration:g} s x {self.rate:g} Hz = {n} ticks, expected 1 to "
                             f"{MAX_TICKS} (phantom_pin.hardware.servo.MAX_TICKS): run in pieces")
        self._n = n
        self._k = 0
        self._stop: tuple[str, str] | None = None
        self._exception: BaseException | None = None
        self._interrupted = False
        self._t_first: float | None = None
        self.velocity.reset()
        if hasattr(self.clamp, "reset"):
            self.clamp.reset()
        self._buffers: dict | None = None
        self._warm_up()
        backend = self.backend
        previous = self._install_sigint()
        gc_was = gc.isenabled()
        if self.disable_gc:
            gc.disable()
        close_error: BaseException | None = None
        device_error: DeviceError | None = None
        other: BaseException | None = None
        opened = False
        try:
            backend.open(self.rate)
            opened = True
            self._allocate(n + 1)
            backend.serve(self._tick)
        except DeviceError as e:
            device_error = e
        except BaseException as e:  # noqa: BLE001 - a second Ctrl-C, a bug: raised below, after the zero torque
            other = e
        finally:
            try:
                backend.close()
            except BaseException as e:  # noqa: BLE001 - raised below, after the record is kept
                close_error = e
            self._restore(previous, gc_was)
        if not opened:  # nothing ran: the device's error as it is
            raise (device_error or other)
        record = self._make_record()
        self.record = record
        if other is not None:
            raise other
        if self._exception is not None:
            e = self._exception
            e.add_note(f"phantom_pin.hardware.ServoLoop: the loop stopped at t = {(self._k - 1) / self.rate:.6g} s "
                       f"with zero torque; its record is in loop.record")
            raise e
        if self._interrupted:
            raise KeyboardInterrupt("servo loop interrupted (Ctrl-C); torques were zeroed first; record in loop.record")
        if device_error is not None or self._stop is not None:
            if device_error is not None and (self._stop is None or self._stop[0] != "device"):
                record.stop_reason, record.stop_message = "device", f"device error: {device_error}"
            t = float(record.times[-1]) if len(record) else 0.0
            message = (f"servo loop stopped at t = {t:.6g} s ({record.stop_reason}): {record.stop_message}; "
                       f"torques zeroed")
            raise SafetyStop(message, reason=record.stop_reason, time=t, record=record) from device_error
        if close_error is not None:
            raise close_error
        self._warn(record)
        return record

    def _warm_up(self) -> None:
        """Call the controllers' models' fast faces once (stateless): their first call compiles (numba: about a
        second), which must not happen inside the first servo tick."""
        terms, todo = [], [self.controller]
        while todo:  # sums' terms and wrapped controllers (MotorSaturation's), a few levels deep
            c = todo.pop()
            terms.append(c)
            if len(terms) < 32:
                todo += list(getattr(c, "terms", ())) + ([c.controller] if hasattr(c, "controller") else [])
        seen = set()
        for c in terms:
            model = getattr(c, "model", None)
            fast = getattr(model, "fast", None)
            if fast is None or id(fast) in seen:
                continue
            seen.add(id(fast))
            theta = np.mean(np.array(model.theta_limits), axis=1)
            fast.gravity(theta)
            fast.tool_point_jacobian(theta)
            fast.mass_matrix(theta)
            fast.nonlinear_effects(theta, np.zeros(3))
            fast.friction(np.zeros(3), smooth=True)

    def _install_sigint(self):
        if threading.current_thread() is not threading.main_thread():
            return None
        previous = signal.getsignal(signal.SIGINT)

        def handler(signum, frame):  # the first Ctrl-C stops the loop cleanly; a second one acts at once
            self._interrupted = True
            signal.signal(signal.SIGINT, previous if previous is not None else signal.default_int_handler)

        signal.signal(signal.SIGINT, handler)
        return previous

    def _restore(self, previous, gc_was: bool) -> None:
        if previous is not None and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, previous)
        if gc_was:
            gc.enable()

    def _allocate(self, rows: int) -> None:
        b = self.backend
        z3 = lambda: np.zeros((rows, 3))  # noqa: E731
        self._buffers = {"theta": z3(), "dtheta": z3(), "tau": z3(), "currents": z3(), "tau_command": z3(),
                         "saturated": np.zeros((rows, 3), dtype=bool), "wall": np.zeros(rows),
                         "compute": np.zeros(rows), "gimbal": z3() if b.has_gimbal else None,
                         "raw": {k: np.zeros((rows,) + tuple(s)) for k, s in b.raw_fields.items()},
                         "winding": z3() if hasattr(self.clamp, "winding_temperature") else None}

    def _tick(self, reading: Reading) -> tuple[np.ndarray, bool]:
        start = time.perf_counter()
        k = self._k
        if self._t_first is None:
            self._t_first = start
        B = self._buffers
        t = k / self.rate
        zero = np.zeros(3)
        theta = np.asarray(reading.theta, dtype=float)
        B["theta"][k] = theta
        if B["gimbal"] is not None and reading.gimbal is not None:
            B["gimbal"][k] = reading.gimbal
        if reading.raw:
            for name, buf in B["raw"].items():
                if name in reading.raw:
                    buf[k] = reading.raw[name]
        B["wall"][k] = start - self._t_first
        stop = None
        tau = zero
        if self._interrupted:
            stop = ("interrupt", "Ctrl-C")
        elif not np.all(np.isfinite(theta)) or (reading.gimbal is not None and not np.all(np.isfinite(reading.gimbal))):
            stop = ("nan", f"non-finite reading theta = {theta.tolist()}, gimbal = {reading.gimbal}")
        if stop is None:
            dtheta = self.velocity.update(theta) if reading.dtheta is None else np.asarray(reading.dtheta, dtype=float)
            B["dtheta"][k] = dtheta
            if k >= self._n:
                self._k = k + 1
                B["compute"][k] = time.perf_counter() - start
                return zero, True  # the run's end: one tick commanding zero
            stop = self._watchdogs(theta, dtheta)
        if stop is None:
            try:
                tau = np.asarray(self.clamp(t, theta, dtheta), dtype=float)
                cmd = self._law.command
                B["tau_command"][k] = cmd
                sat = getattr(self.clamp, "last_saturated", None)
                if sat is not None:
                    B["saturated"][k] = sat
                if B["winding"] is not None:
                    B["winding"][k] = self.clamp.winding_temperature
                if tau.shape != (3,) or not (np.all(np.isfinite(tau)) and np.all(np.isfinite(cmd))):
                    bad = cmd if not np.all(np.isfinite(cmd)) else tau
                    stop = ("nan", f"non-finite torque {np.asarray(bad).tolist()} from the controller at t = {t:.6g} s")
                    tau = zero
            except BaseException as e:  # noqa: BLE001 - a failing controller: zero torque, raised after the run
                self._exception = e
                stop = ("controller", f"{type(e).__name__}: {e}")
                tau = zero
        self._k = k + 1
        if stop is not None:
            self._stop = stop
            B["tau"][k] = 0.0
            B["currents"][k] = 0.0
            B["compute"][k] = time.perf_counter() - start
            return zero, True
        B["tau"][k] = tau
        B["currents"][k] = self._amp * tau
        B["compute"][k] = time.perf_counter() - start
        return tau, False

    def _watchdogs(self, theta: np.ndarray, dtheta: np.ndarray) -> tuple[str, str] | None:
        if self.workspace is not None:
            lo, hi, plo, phi = self.workspace
            d = theta[1] - theta[2]
            if np.any(theta < lo) or np.any(theta > hi) or not (plo <= d <= phi):
                i = int(np.flatnonzero((theta < lo) | (theta > hi))[0]) if np.any((theta < lo) | (theta > hi)) else -1
                where = (f"theta{i + 1} = {theta[i]:.4f} rad outside [{lo[i]:.4f}, {hi[i]:.4f}]" if i >= 0 else
                         f"theta2 - theta3 = {d:.4f} rad outside [{plo:.4f}, {phi:.4f}]")
                return "workspace", f"workspace watchdog: {where} (limits widened by the margin)"
        if self.max_velocity is not None:
            over = np.abs(dtheta) > self.max_velocity
            if np.any(over):
                i = int(np.flatnonzero(over)[0])
                return "velocity", (f"velocity watchdog: |dtheta{i + 1}| = {abs(dtheta[i]):.4g} rad/s > "
                                    f"{self.max_velocity[i]:.4g} rad/s")
        return None

    def _make_record(self) -> ServoRecord:
        B = self._buffers
        rows = self._k
        if B is None:
            B, rows = {"theta": np.zeros((0, 3)), "dtheta": np.zeros((0, 3)), "tau": np.zeros((0, 3)),
                       "currents": np.zeros((0, 3)), "tau_command": np.zeros((0, 3)),
                       "saturated": np.zeros((0, 3), dtype=bool), "wall": np.zeros(0), "compute": np.zeros(0),
                       "gimbal": None, "raw": {}, "winding": None}, 0
        cut = lambda a: None if a is None else a[:rows].copy()  # noqa: E731
        stop, message = (None, "") if self._stop is None else self._stop
        return ServoRecord(times=np.arange(rows) / self.rate, theta=cut(B["theta"]), dtheta=cut(B["dtheta"]),
                           tau=cut(B["tau"]), currents=cut(B["currents"]), tau_command=cut(B["tau_command"]),
                           saturated=cut(B["saturated"]), wall_time=cut(B["wall"]), compute_time=cut(B["compute"]),
                           rate=self.rate, backend=self.backend.name, realtime=bool(self.backend.realtime),
                           gimbal=cut(B["gimbal"]), raw={k: cut(v) for k, v in B["raw"].items()},
                           winding_temperature=cut(B["winding"]), stop_reason=stop, stop_message=message)

    def _warn(self, record: ServoRecord) -> None:
        if np.any(record.saturated):
            count = np.count_nonzero(record.saturated, axis=0).tolist()
            warnings.warn(f"servo loop: torque clipped at the {self.limit if isinstance(self.limit, str) else 'clamp'}"
                          f" limit in {count} of {len(record)} ticks per joint (record.saturated)", SaturationWarning,
                          stacklevel=3)
        if record.realtime and len(record) > 2:
            s = record.timing()
            if s.overruns:
                warnings.warn(f"servo loop at {self.rate:g} Hz overran {s.overruns} of {len(record) - 1} periods "
                              f"(longest {1e3 * s.longest_period:.3g} ms; jitter p99 {1e6 * s.jitter[99.0]:.0f} us)",
                              TimingWarning, stacklevel=3)

    def __repr__(self) -> str:
        return f"ServoLoop({self.backend!r}, {type(self.controller).__name__}, rate={self.rate:g})"

"""Device I/O of the Premium 1.5: encoder counts <-> theta, motor currents <-> joint torques, velocity from counts.

Each paper angle theta_i is driven by motor i alone through its capstan (ratio r_i = motor angle / theta_i,
data file ``transmission.ratio``) and measured by that motor's encoder (HEDM-5500, ``encoder``), so every map
here is diagonal, joint by joint (docs/device.md):

    theta_i = offset_i + s_enc_i * counts_i * q_i,        q_i = 2 pi / (quadrature * cpr * r_i)   [rad/count]
    tau_i   = s_mot_i * r_i * k_t * I_i                                                            [N m]

with cpr = 1024 lines per motor revolution (data file) decoded x4 (`encoder.decoding`) (4096 counts per motor
revolution, as mahilab's DAQ does: QuadMode::X4), k_t the Maxon RE 25's torque constant. The data file gives
**no efficiency** (neither of the capstans nor a torque efficiency of the motor; the Maxon "max. efficiency
87 %" is electrical-to-mechanical power at one operating point, not a torque factor), so torque = ratio x torque constant x current, as mahilab/Phantom drives real
hardware (cpp/src/PhantomHardware.hpp: I = tau / Eta / Kt). The motor's own friction (its no-load current)
is not subtracted here: it is part of the joint friction that Table 2 identifies.

Calibration (explicit parameters of :class:`Device`): the encoders are incremental, so theta is known only up
to the offsets theta(counts = 0). The data file gives no homing procedure of SensAble's; mahilab zeroes the
counters with the arm held at the paper's zero configuration theta = 0 (upper arm horizontal, forearm hanging
vertically), which is this module's default reference pose (``offset = 0``). Directions ``encoder_direction``
and ``motor_direction`` (+1 or -1 per joint) absorb the wiring of a given set-up (mahilab's wiring needs
(-1, -1, -1) on the encoders and (+1, -1, -1) on the motors); the defaults +1 mean positive counts and positive
currents are positive theta and positive torque on theta.

Counts are integers: :func:`theta_to_counts` rounds to the nearest count (ties away from zero, the rounding of
:meth:`phantom_description.actuation.Actuation.counts`, which also holds the ratios, k_t and the quantum: one
implementation), so ``counts_to_theta(theta_to_counts(theta))`` is within half a count, q_i / 2, of theta.

Velocity: :class:`VelocityEstimator` (streaming) and :func:`estimate_velocity` (batch, the same filter): the
backward difference of theta through a first-order low-pass, with the delay and the quantisation noise given
in closed form by :func:`velocity_filter_delay` and :func:`velocity_noise_std`.

OpenHaptics (:class:`HDConvention`): the HD API reports joint angles j [rad] (its third is absolute, as theta3)
and takes joint torques in mN m; a convention of signs s_i and offsets o_i maps them, theta_i = s_i j_i + o_i and
HD torque_i [mN m] = 1000 s_i tau_i (the power-consistent map of the same convention). Used by the OpenHaptics
backend and by the loaders of OpenHaptics logs.

Units: counts, amperes, radians, N m on theta, seconds. Arrays of shape (..., 3). Conventions:
docs/conventions.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from phantom_description.actuation import Actuation, load_actuation
from phantom_description.checks import as_vec3
from phantom_description.errors import ArgumentError, ArgumentTypeError

__all__ = [
    "DEFAULT_VELOCITY_CUTOFF",
    "Device",
    "HDConvention",
    "VelocityEstimator",
    "ButterworthVelocityEstimator",
    "counts_to_theta",
    "theta_to_counts",
    "current_to_torque",
    "torque_to_current",
    "default_device",
    "estimate_velocity",
    "velocity_filter_coefficients",
    "velocity_filter_delay",
    "velocity_noise_std",
]

#: Default cut-off [Hz] of the velocity filter: mahilab/Phantom's default on real hardware (a 2nd-order
#: Butterworth at 50 Hz). Here first order: at dt = 1 ms its delay is 3.2 ms and its quantisation noise
#: 0.011 rad/s (1 sigma) on theta2/theta3 (velocity_filter_delay, velocity_noise_std).
DEFAULT_VELOCITY_CUTOFF = 50.0

#: Counts beyond this magnitude are refused (int64 headroom; 2**53 keeps them exact in float64).
_MAX_COUNTS = 2**53


def _direction(x, name: str) -> np.ndarray:
    if x is None:
        return np.ones(3)
    a = as_vec3(x, name, "single")
    if not np.all(np.abs(a) == 1.0):
        raise ValueError(f"{name} must hold +1 or -1 per joint, got {a.tolist()}")
    return a


@dataclass(frozen=True, eq=False)
class Device:
    """The Premium 1.5's I/O: the drives of the data file and one set-up's calibration (explicit parameters).

    Build with ``Device()`` (packaged data file) or ``Device(actuation, offset=...)``. The constants are those of
    :class:`phantom_description.actuation.Actuation` (the one implementation of ratios, torque constant, limits,
    encoder quantum and rounding), exposed per joint theta1..theta3 (read-only arrays of 3):

    - ``ratio`` r_i [1], ``torque_constant`` k_t [N m/A], ``torque_per_ampere`` r_i k_t [N m/A] on theta;
    - ``counts_per_motor_revolution`` (1024 lines x 4, quadrature) and ``quantum`` q_i [rad/count] on theta.

    Calibration: ``offset`` theta at zero counts [rad] (default 0: counters zeroed at theta = 0, module
    docstring), ``encoder_direction``, ``motor_direction`` (+1/-1 per joint).
    """

    actuation: Actuation | None = None
    offset: np.ndarray | None = None
    encoder_direction: np.ndarray | None = None
    motor_direction: np.ndarray | None = None
    ratio: np.ndarray = field(init=False)
    torque_constant: float = field(init=False)
    counts_per_motor_revolution: float = field(init=False)
    quantum: np.ndarray = field(init=False)
    torque_per_ampere: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        act = self.actuation if self.actuation is not None else load_actuation()
        if not isinstance(act, Actuation):
            raise TypeError(f"actuation must be a phantom_description.actuation.Actuation (load_actuation()), "
                            f"got {type(act).__name__}")
        offset = np.zeros(3) if self.offset is None else as_vec3(self.offset, "offset", "single").copy()
        enc = _direction(self.encoder_direction, "encoder_direction")
        mot = _direction(self.motor_direction, "motor_direction")
        tpa = np.array(act.ratio * act.torque_constant)
        for a in (offset, enc, mot, tpa):
            a.setflags(write=False)
        for k, v in (("actuation", act), ("offset", offset), ("encoder_direction", enc), ("motor_direction", mot),
                     ("ratio", act.ratio), ("torque_constant", act.torque_constant),
                     ("counts_per_motor_revolution", act.counts_per_revolution),
                     ("quantum", act.encoder_quantum), ("torque_per_ampere", tpa)):
            object.__setattr__(self, k, v)

    # -- encoders --------------------------------------------------------------------------------------------------
    def counts_to_theta(self, counts) -> np.ndarray:
        """theta [rad] (..., 3) of encoder counts (..., 3): offset + direction x counts x quantum.

        ``counts`` must be integers: an integer array, or floats holding integral values (a DAQ that
        returns doubles); anything else raises ValueError naming ``counts``.
        """
        return self.offset + self.encoder_direction * self.actuation.theta_from_counts(_as_counts(counts))

    def theta_to_counts(self, theta) -> np.ndarray:
        """Encoder counts (..., 3), int64, that read closest to theta [rad]: round((theta - offset) / quantum).

        Rounding to the nearest count, ties away from zero (:meth:`Actuation.counts`): the round trip
        ``counts_to_theta(theta_to_counts(theta))`` is within quantum / 2 of theta.
        """
        theta = as_vec3(theta, "theta")
        rel = self.encoder_direction * (theta - self.offset)
        if np.any(np.abs(rel) / self.quantum > _MAX_COUNTS):
            raise ValueError(f"theta is too far from the offset to be a count (|counts| > 2**53), got "
                             f"max |theta| = {np.max(np.abs(theta)):.6g} rad")
        return self.actuation.counts(rel)

    # -- motors ----------------------------------------------------------------------------------------------------
    def current_to_torque(self, current) -> np.ndarray:
        """Joint torque on theta [N m] (..., 3) of motor currents [A] (..., 3): direction x r_i k_t I_i."""
        return self.motor_direction * self.actuation.torque_from_currents(current)

    def torque_to_current(self, tau) -> np.ndarray:
        """Motor currents [A] (..., 3) that produce the joint torque tau on theta [N m] (..., 3).

        No saturation here: the motors' limits are applied by the controllers (phantom_pin.control).
        """
        return self.motor_direction * self.actuation.currents(tau)

    def tool_resolution(self, theta) -> np.ndarray:
        """Tool-point displacement [m] (..., 3) of one count of each joint at theta (..., 3): |a_i| q_i.

        |a_i| is the norm of column i of the tool point's Jacobian (the levers r = l1 cos t2 + l2 sin t3, l1, l2:
        phantom_pin.capability), from the closed form's body Jacobian, eq. (6).
        """
        from . import closed_form as cf

        lever = np.linalg.norm(cf.body_jacobian(as_vec3(theta, "theta"))[..., :3, :], axis=-2)
        return lever * self.quantum


@dataclass(frozen=True)
class HDConvention:
    """How OpenHaptics' joint angles and torques map to the paper's theta and torques on theta.

    theta_i = signs_i j_i + offsets_i [rad] (j: ``HD_CURRENT_JOINT_ANGLES``, the third absolute like theta3), and
    HD joint torque_i [mN m] = 1000 signs_i tau_i [tau in N m] (``HD_CURRENT_JOINT_TORQUE``): the map of the same
    convention, so that the power j' . tau_HD equals theta' . tau. ``signs`` are +1 or -1 per joint.

    The defaults are the Premium 1.5's convention as OpenHaptics documents it, **not verified on a device**
    (docs/hardware.md; phantom_pin.hardware.fit_hd_calibration measures it):

    - signs (-1, +1, +1): the OpenHaptics Reference's joint-angle table, "For PHANTOM devices: Turret Left +, Thigh
      Up +, Shin Up +", against the paper's theta (theta1 positive swings the arm to the user's right, +x_s;
      theta2 positive raises the elbow; theta3 positive swings the forearm's tip forward and up); the Omni/Touch
      drivers negate j0 the same way (waist = -j0);
    - offsets 0: OpenHaptics' zero is the reset position, "all links are orthogonal" (Programmer's Guide, p. 5-9;
      SensAble's CommandJointTorque example springs the joints to j = 0), which is the paper's theta = 0 (upper arm
      horizontal, forearm vertical);
    - the torque sign (positive HD torque drives j positive) is the example's: its spring 1000 (0 - j) mN m
      restores only if so.
    """

    signs: tuple[float, float, float] = (-1.0, 1.0, 1.0)
    offsets: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        s = _direction(self.signs, "signs")
        o = as_vec3(self.offsets, "offsets", "single", bound=2.0 * math.pi, unit="rad")
        object.__setattr__(self, "signs", tuple(float(x) for x in s))
        object.__setattr__(self, "offsets", tuple(float(x) for x in o))

    def theta(self, joint_angles) -> np.ndarray:
        """theta (..., 3) [rad] of HD joint angles (..., 3) [rad]."""
        return np.asarray(self.signs) * as_vec3(joint_angles, "joint_angles") + np.asarray(self.offsets)

    def joint_angles(self, theta) -> np.ndarray:
        """HD joint angles (..., 3) [rad] of theta (..., 3) [rad] (the inverse of :meth:`theta`)."""
        return np.asarray(self.signs) * (as_vec3(theta, "theta") - np.asarray(self.offsets))

    def hd_torque(self, tau) -> np.ndarray:
        """HD joint torques (..., 3) [mN m] of torques on theta (..., 3) [N m]."""
        return 1000.0 * np.asarray(self.signs) * as_vec3(tau, "tau")

    def torque(self, hd_torque) -> np.ndarray:
        """Torques on theta (..., 3) [N m] of HD joint torques (..., 3) [mN m] (the inverse of :meth:`hd_torque`)."""
        return np.asarray(self.signs) * as_vec3(hd_torque, "hd_torque", bound=1e7, unit="mN m") / 1000.0


def _as_counts(counts) -> np.ndarray:
    """``counts`` as an int64 array (..., 3) of encoder counts, each exact: |counts| <= 2**53 (so that they are also
    exact as float64), refusing non-integral values, booleans and other kinds (errors name ``counts``)."""
    if isinstance(counts, (bool, np.bool_)) or counts is None or isinstance(counts, (str, bytes)):
        raise ArgumentTypeError(f"counts must be integers (an integer array of shape (..., 3)), got "
                                f"{type(counts).__name__} {counts!r}")
    try:
        a = np.asarray(counts)
    except (TypeError, ValueError, OverflowError):
        raise ArgumentTypeError(f"counts must be an integer array of shape (..., 3), got {type(counts).__name__}") from None
    if a.dtype.kind == "O" and all(isinstance(v, int) and not isinstance(v, bool) for v in a.ravel().tolist()):
        big = next((v for v in a.ravel().tolist() if abs(v) > _MAX_COUNTS), None)  # Python ints beyond int64
        if big is not None:
            raise ArgumentError(f"counts must have |counts| <= 2**53 (exact as int64 and float64), got {big}")
        a = a.astype(np.int64)
    if a.dtype.kind in "iu":
        if a.ndim < 1 or a.shape[-1] != 3:
            raise ArgumentError(f"counts must have shape (..., 3), got {a.shape}")
        over = (a > _MAX_COUNTS) | ((a < -_MAX_COUNTS) if a.dtype.kind == "i" else False)
        if np.any(over):
            raise ArgumentError(f"counts must have |counts| <= 2**53 (exact as int64 and float64), got "
                                f"{a[over].ravel()[0]} ({a.dtype})")
        return a.astype(np.int64)
    if a.dtype.kind != "f":
        raise ArgumentTypeError(f"counts must be integers (an integer array of shape (..., 3)), got dtype {a.dtype}")
    a = as_vec3(a, "counts")
    if not np.all(a == np.round(a)):
        bad = a[a != np.round(a)].ravel()[0]
        raise ArgumentError(f"counts must be integral values (encoder counts), got {bad!r}")
    if np.any(np.abs(a) > _MAX_COUNTS):
        raise ArgumentError("counts must have |counts| <= 2**53 (exact as int64 and float64)")
    return a.astype(np.int64)


@lru_cache(maxsize=1)
def default_device() -> Device:
    """The :class:`Device` of the packaged data file with the default calibration (offset 0, directions +1)."""
    return Device()


def counts_to_theta(counts) -> np.ndarray:
    """theta [rad] (..., 3) of encoder counts (..., 3), default calibration (:meth:`Device.counts_to_theta`)."""
    return default_device().counts_to_theta(counts)


def theta_to_counts(theta) -> np.ndarray:
    """Nearest integer counts (..., 3) of theta [rad], default calibration (:meth:`Device.theta_to_counts`)."""
    return default_device().theta_to_counts(theta)


def current_to_torque(current) -> np.ndarray:
    """Joint torques [N m] on theta of motor currents [A], (..., 3) (:meth:`Device.current_to_torque`)."""
    return default_device().current_to_torque(current)


def torque_to_current(tau) -> np.ndarray:
    """Motor currents [A] of joint torques [N m] on theta, (..., 3) (:meth:`Device.torque_to_current`)."""
    return default_device().torque_to_current(tau)


# --- velocity from counts -----------------------------------------------------------------------------------------


def _dt_cutoff(dt, cutoff) -> tuple[float, float]:
    try:
        dt, cutoff = float(dt), float(cutoff)
    except (TypeError, ValueError):
        raise ValueError(f"dt and cutoff must be numbers, got dt = {dt!r}, cutoff = {cutoff!r}") from None
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be a positive finite sample time [s], got {dt!r}")
    if not (math.isfinite(cutoff) and 0.0 < cutoff < 0.5 / dt):
        raise ValueError(f"cutoff must be a frequency [Hz] in (0, Nyquist = {0.5 / dt:g}), got {cutoff!r}")
    return dt, cutoff


def velocity_filter_coefficients(dt: float, cutoff: float = DEFAULT_VELOCITY_CUTOFF) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of the estimator v_k = a v_{k-1} + (1 - a) (theta_k - theta_{k-1}) / dt, a = exp(-2 pi cutoff dt).

    The transfer function theta -> v is H(z) = (1 - a) (1 - z^-1) / (dt (1 - a z^-1)) (scipy's lfilter form):
    a backward difference through a first-order low-pass with unit gain at DC (the pole is the exact
    discretisation of 1 / (1 + s / (2 pi cutoff))).
    """
    dt, cutoff = _dt_cutoff(dt, cutoff)
    p = math.exp(-2.0 * math.pi * cutoff * dt)
    g = (1.0 - p) / dt
    return np.array([g, -g]), np.array([1.0, -p])


def velocity_filter_delay(dt: float, cutoff: float = DEFAULT_VELOCITY_CUTOFF) -> float:
    """Low-frequency delay [s] of the estimate behind the true velocity: dt (1/2 + a / (1 - a)).

    The backward difference lags by half a sample; the low-pass's group delay at DC is a / (1 - a) samples
    (about 1 / (2 pi cutoff) when cutoff << 1 / dt). Below about cutoff / 3 the estimate is the true velocity
    delayed by this (tests/test_device.py measures it).
    """
    dt, cutoff = _dt_cutoff(dt, cutoff)
    p = math.exp(-2.0 * math.pi * cutoff * dt)
    return dt * (0.5 + p / (1.0 - p))


def velocity_noise_std(quantum, dt: float, cutoff: float = DEFAULT_VELOCITY_CUTOFF) -> np.ndarray:
    """Standard deviation [rad/s] of the estimate's quantisation noise, per joint: (q / sqrt 12) / dt x gain.

    Model: the rounding error of each sample is white and uniform on [-q/2, q/2] (variance q^2 / 12), which
    holds while the arm moves by more than a few counts between slow changes of speed; at rest or at a
    constant speed of a rational number of counts per sample the error is not white. The filter's noise
    gain on white input is sqrt(sum h_k^2) = (1 - a) sqrt(2 / (1 + a)) (impulse response of (1 - z^-1)
    through the low-pass). ``quantum`` (3,) [rad] is :attr:`Device.quantum`.
    """
    dt, cutoff = _dt_cutoff(dt, cutoff)
    q = as_vec3(quantum, "quantum", "single")
    p = math.exp(-2.0 * math.pi * cutoff * dt)
    return q / math.sqrt(12.0) / dt * (1.0 - p) * math.sqrt(2.0 / (1.0 + p))


def estimate_velocity(theta, dt: float, cutoff: float = DEFAULT_VELOCITY_CUTOFF) -> np.ndarray:
    """Velocity estimates [rad/s] (N, 3) of theta samples (N, 3) taken every ``dt`` [s] (batch face).

    The filter of :func:`velocity_filter_coefficients`, started at rest at the first sample (the first
    estimate is 0): the same numbers as feeding the samples one by one to :class:`VelocityEstimator`.
    """
    from scipy.signal import lfilter

    theta = as_vec3(theta, "theta", "rows")
    b, a = velocity_filter_coefficients(dt, cutoff)
    # Start at rest at theta[0]: filter theta - theta[0] from zero initial conditions.
    return lfilter(b, a, theta - theta[0], axis=0)


class _StreamingVelocity:
    """What both streaming estimators share: ``update(theta)`` takes one (3,) sample [rad] and returns the estimate
    (3,) [rad/s], the first sample starting it at rest (0); ``reset()``; ``velocity``. A subclass gives
    ``_filter(d)``, the new estimate from the difference d = theta_k - theta_(k-1), and ``_reset_filter()``."""

    def reset(self) -> None:
        """Forget the history: the next sample restarts the estimate at rest."""
        self._last: np.ndarray | None = None
        self._v = np.zeros(3)
        self._reset_filter()

    def _reset_filter(self) -> None:
        pass

    def _filter(self, d: np.ndarray) -> np.ndarray:  # pragma: no cover - each estimator has its own
        raise NotImplementedError

    @property
    def velocity(self) -> np.ndarray:
        """The latest estimate [rad/s] (a copy)."""
        return self._v.copy()

    def update(self, theta) -> np.ndarray:
        """Feed one sample theta (3,) [rad]; return the velocity estimate (3,) [rad/s]."""
        theta = np.asarray(theta, dtype=float)
        if self._last is None:
            self._last = theta.copy()
            return self._v.copy()
        self._v = self._filter(theta - self._last)
        self._last = theta.copy()
        return self._v.copy()


class VelocityEstimator(_StreamingVelocity):
    """Streaming velocity estimate from theta samples every ``dt`` [s] (the filter of
    :func:`velocity_filter_coefficients`; delay :attr:`delay`, noise :func:`velocity_noise_std`).

    ``update(theta)`` takes one (3,) sample and returns the estimate (3,) [rad/s]; the first sample
    initialises it at rest (returns 0). ``update`` does not check its argument (1 kHz loops).
    """

    def __init__(self, dt: float = 1e-3, cutoff: float = DEFAULT_VELOCITY_CUTOFF) -> None:
        self.dt, self.cutoff = _dt_cutoff(dt, cutoff)
        b, a = velocity_filter_coefficients(self.dt, self.cutoff)
        self._g, self._p = float(b[0]), float(-a[1])
        self.delay = velocity_filter_delay(self.dt, self.cutoff)
        self.reset()

    def _filter(self, d: np.ndarray) -> np.ndarray:
        return self._p * self._v + self._g * d


class ButterworthVelocityEstimator(_StreamingVelocity):
    """Streaming velocity from theta samples every ``dt`` [s]: the backward difference through a digital Butterworth
    low-pass of ``order`` (default 2) at ``cutoff`` [Hz] (default 50), designed at the sample rate (bilinear
    transform with pre-warping, scipy.signal.butter): mahilab/Phantom's filter on their 2 kHz rig. Unit gain at DC;
    its low-frequency delay is dt / 2 plus the low-pass's group delay at DC, :attr:`delay` [s] (0.25 ms + 4.49 ms =
    4.74 ms for the defaults at 2 kHz, against 3.19 ms for the first-order :class:`VelocityEstimator` there).

    Same interface as :class:`VelocityEstimator`: ``update(theta)`` -> (3,) [rad/s], the first sample starting at
    rest; ``reset()``; ``velocity``. ``update`` does not check its argument (servo loops).
    """

    def __init__(self, dt: float = 5e-4, cutoff: float = DEFAULT_VELOCITY_CUTOFF, order: int = 2) -> None:
        from scipy.signal import butter, group_delay

        self.dt, self.cutoff = _dt_cutoff(dt, cutoff)
        if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= 8:
            raise ValueError(f"order must be an integer from 1 to 8, got {order!r}")
        self.order = order
        b, a = butter(order, cutoff, fs=1.0 / self.dt)
        self._b, self._a = np.asarray(b, dtype=float), np.asarray(a, dtype=float)
        w, gd = group_delay((b, a), w=[1e-6], fs=1.0 / self.dt)
        self.delay = self.dt * (0.5 + float(gd[0]))
        self.reset()

    def _reset_filter(self) -> None:
        self._z = np.zeros((self.order, 3))  # direct form II transposed state, per joint

    def _filter(self, d: np.ndarray) -> np.ndarray:
        x = d / self.dt
        b, a, z = self._b, self._a, self._z
        y = b[0] * x + z[0]
        for i in range(self.order - 1):
            z[i] = b[i + 1] * x + z[i + 1] - a[i + 1] * y
        z[self.order - 1] = b[self.order] * x - a[self.order] * y
        return y

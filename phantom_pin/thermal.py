"""Motor heat: a two-node thermal network per motor, and a torque limit that lets peaks through safely.

Each of the three Maxon RE 25 (data file ``[motor]``) is maxon's two-body model, winding w and housing h, in
degrees Celsius (docs/control.md has the numbers and the plots):

    C_w dT_w/dt = P - (T_w - T_h) / R_th1                          winding
    C_h dT_h/dt = (T_w - T_h) / R_th1 - (T_h - T_a) / R_th2        housing (stator and case)
    P = R(T_w) I^2,   R(T_w) = R_ref (1 + alpha (T_w - T_ref))      copper's resistance rises with temperature

with C_w = tau_w / R_th1 and C_h = tau_m / R_th2 (maxon's two thermal time constants, the usual reading), T_a the
ambient temperature (``ambient``, 25 degC by default; the network starts at it) and I the current the motor draws
for the torque tau_i on theta, I = tau_i / (r_i k_t) (:meth:`phantom_pin.device.Device.torque_to_current`; the
sign does not matter). Copper's temperature coefficient is modelled: it makes the heating grow with temperature,
and above I^2 = 1 / (alpha R_ref (R_th1 + R_th2)), I = 2.62 A here, there is no steady state (the winding would heat
without bound), so the stall current (5.5 A) can only ever be held for seconds. Friction and iron losses are left
out, as in maxon's own formulas.

**Closed form.** For a constant current the network is linear, x' = A(I) x + b(I) with x = (T_w, T_h), and A has
real eigenvalues (its off-diagonal entries are positive), so x(t) = e^{At} x0 + (int_0^t e^{As} ds) b in closed form
(:func:`step_response`, Sylvester's formula for the 2 x 2 exponential). The steady winding temperature is maxon's
T_w = (T_a + k (1 - alpha T_ref)) / (1 - alpha k), k = (R_th1 + R_th2) R_ref I^2, and the largest current that the
winding holds at T_max indefinitely is I_max = sqrt((T_max - T_a) / ((R_th1 + R_th2) R(T_max)))
(:meth:`MotorThermal.max_continuous_current`).

**Sampled.** :meth:`ThermalNetwork.advance` holds the current over a sample of length dt (the amplifier holds its
set-point) and steps the linear network exactly for a constant power, x_{k+1} = Phi x_k + Gamma P_k, with
P_k = R(T_mid) I_k^2 at the sample's mid-point winding temperature (predicted with R(T_w,k)). Its only error against
the continuous model is that of this midpoint rule for the resistance's rise within a sample: second order in dt,
4e-9 K at 1 kHz over 100 s and 1e-5 K at dt = 50 ms over 200 s at twice the nominal torque (tests/test_thermal.py).
The state is kept as the rises over ambient, so a motor without current stays exactly at ambient.

**The thermal torque limit** (:class:`ThermalLimit`): a discrete barrier on the winding temperature. For the next
sample it allows the largest power for which the network's exact one-sample prediction satisfies

    T_max - T_w,k+1 >= exp(-dt / approach_time) (T_max - T_w,k),

so the winding can approach T_max no faster than exponentially with time constant ``approach_time`` (0.5 s by
default) and never exceeds it (by induction, in the sampled network; the continuous one, replaying the applied
currents, exceeds it by at most the sampled network's error: 3e-6 K at dt = 50 ms). The command passes in full, up to the peak
(stall) torque, until the winding is within about approach_time x its rate of rise of T_max; then it is cut back
continuously (no step: the allowed torque is a continuous function of the temperatures) to the torque that holds the
winding at T_max, which falls as the housing heats to the sustained torque r_i k_t I_max
(:attr:`ThermalLimit.sustained_torque`). The interface a saturation uses, once per sample: ``tau = limit(tau_cmd,
dt)`` (or :meth:`ThermalLimit.bound` then :meth:`ThermalLimit.advance`), ``limit.winding_temperature`` [degC] (3,).

Caveats (docs/control.md): R_th2 is maxon's free-air value; a motor inside the Premium's base may run hotter. The
model starts at ambient and has no temperature sensor: on a device whose motors are already warm it over-estimates
the margin (start it with :meth:`ThermalNetwork.set_temperatures`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from phantom_description.actuation import Actuation, load_actuation
from phantom_description.checks import as_positive_float, as_real, as_vec3
from phantom_description.device_data import DeviceData, load_device_data
from phantom_description.errors import ArgumentError

from .device import Device

__all__ = ["MotorThermal", "ThermalNetwork", "ThermalLimit", "load_motor_thermal", "step_response", "resolve_limit",
           "LIMITS",
           "DEFAULT_AMBIENT", "DEFAULT_APPROACH_TIME"]

#: The torque limits a saturation accepts: the two constant ones of phantom_description.actuation and this module's.
LIMITS = ("continuous", "peak", "thermal")
#: Ambient temperature [degC] of the network by default (maxon's catalogue reference).
DEFAULT_AMBIENT = 25.0
#: Time constant [s] with which the thermal limit lets the winding approach its maximum (module docstring): short
#: against the winding's 12 s, so that little of the peak is given away, long against the 1 ms sample and a hand's
#: reaction, so that the force fades rather than drops.
DEFAULT_APPROACH_TIME = 0.5


@dataclass(frozen=True)
class MotorThermal:
    """Electrical and thermal data of one motor (build with :func:`load_motor_thermal`; data file ``[motor]``).

    ``resistance`` R_ref [Ohm] at ``reference_temperature`` T_ref [degC]; ``alpha`` [1/K] copper's temperature
    coefficient; ``r_th1`` winding-housing and ``r_th2`` housing-ambient thermal resistances [K/W]; ``tau_winding``
    and ``tau_motor`` [s] maxon's thermal time constants; ``max_winding_temperature`` [degC]; ``ambient_range``
    (lower, upper) [degC], the rated ambient; ``nominal_current`` [A] (the catalogue's, for comparison only).
    """

    resistance: float
    reference_temperature: float
    alpha: float
    r_th1: float
    r_th2: float
    tau_winding: float
    tau_motor: float
    max_winding_temperature: float
    ambient_range: tuple[float, float]
    nominal_current: float

    def __post_init__(self) -> None:
        for name in ("resistance", "alpha", "r_th1", "r_th2", "tau_winding", "tau_motor", "nominal_current"):
            as_positive_float(getattr(self, name), f"MotorThermal.{name}")
        as_real(self.reference_temperature, "MotorThermal.reference_temperature", "degC")
        t_max = as_real(self.max_winding_temperature, "MotorThermal.max_winding_temperature", "degC")
        lo, hi = (as_real(v, "MotorThermal.ambient_range", "degC") for v in self.ambient_range)
        if not lo < hi < t_max:
            raise ArgumentError(f"MotorThermal.ambient_range must be increasing and below max_winding_temperature "
                                f"= {t_max:g} degC, got {self.ambient_range!r}")

    @property
    def winding_capacity(self) -> float:
        """C_w = tau_w / R_th1 [J/K]."""
        return self.tau_winding / self.r_th1

    @property
    def housing_capacity(self) -> float:
        """C_h = tau_m / R_th2 [J/K]."""
        return self.tau_motor / self.r_th2

    def winding_resistance(self, temperature):
        """R(T) = R_ref (1 + alpha (T - T_ref)) [Ohm] at the winding temperature ``temperature`` [degC]."""
        return self.resistance * (1.0 + self.alpha * (np.asarray(temperature, dtype=float) - self.reference_temperature))

    def check_ambient(self, ambient) -> float:
        """``ambient`` [degC] as a float, inside the rated ambient range (ArgumentError naming it otherwise)."""
        a = as_real(ambient, "ambient", "degC")
        lo, hi = self.ambient_range
        if not lo <= a <= hi:
            raise ArgumentError(f"ambient must be a temperature [degC] in the motor's rated ambient range [{lo:g}, "
                                f"{hi:g}] degC, got {ambient!r}")
        return a

    def max_continuous_current(self, ambient: float = DEFAULT_AMBIENT) -> float:
        """The largest current [A] the winding holds at its maximum indefinitely (maxon's formula, docstring)."""
        a = self.check_ambient(ambient)
        t = self.max_winding_temperature
        return math.sqrt((t - a) / ((self.r_th1 + self.r_th2) * float(self.winding_resistance(t))))

    def steady_winding_temperature(self, current, ambient: float = DEFAULT_AMBIENT) -> np.ndarray:
        """Steady winding temperature [degC] at a constant ``current`` [A] (maxon's formula; inf at and beyond the
        runaway current 1 / sqrt(alpha R_ref (R_th1 + R_th2)))."""
        a = self.check_ambient(ambient)
        k = (self.r_th1 + self.r_th2) * self.resistance * np.asarray(current, dtype=float) ** 2
        den = 1.0 - self.alpha * k
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(den > 0.0, (a + k * (1.0 - self.alpha * self.reference_temperature)) / den, np.inf)

    def system(self, current, ambient: float = DEFAULT_AMBIENT) -> tuple[np.ndarray, np.ndarray]:
        """(A (..., 2, 2), b (..., 2)) of x' = A x + b, x = (T_w, T_h), at constant ``current`` [A] (...,)."""
        i2 = np.asarray(current, dtype=float) ** 2
        cw, ch, r1, r2 = self.winding_capacity, self.housing_capacity, self.r_th1, self.r_th2
        A = np.empty(i2.shape + (2, 2))
        A[..., 0, 0] = (self.alpha * self.resistance * i2 - 1.0 / r1) / cw
        A[..., 0, 1] = 1.0 / (r1 * cw)
        A[..., 1, 0] = 1.0 / (r1 * ch)
        A[..., 1, 1] = -(1.0 / r1 + 1.0 / r2) / ch
        b = np.empty(i2.shape + (2,))
        b[..., 0] = self.resistance * i2 * (1.0 - self.alpha * self.reference_temperature) / cw
        b[..., 1] = ambient / (r2 * ch)
        return A, b


def load_motor_thermal(data: DeviceData | None = None) -> MotorThermal:
    """The motors' thermal data of the data file (:meth:`phantom_description.device_data.DeviceData.motor_thermal`)."""
    m = (data or load_device_data()).motor_thermal()
    return MotorThermal(
        resistance=m["terminal_resistance"], reference_temperature=m["resistance_reference_temperature"],
        alpha=m["resistance_temperature_coefficient"], r_th1=m["thermal_resistance_winding_housing"],
        r_th2=m["thermal_resistance_housing_ambient"], tau_winding=m["thermal_time_constant_winding"],
        tau_motor=m["thermal_time_constant_motor"], max_winding_temperature=m["max_winding_temperature"],
        ambient_range=(m["ambient_min"], m["ambient_max"]), nominal_current=m["nominal_current"])


def _propagator(A: np.ndarray, t) -> tuple[np.ndarray, np.ndarray]:
    """(e^{At}, int_0^t e^{As} ds) of 2 x 2 matrices A (..., 2, 2) with real distinct eigenvalues, times t (...).

    Sylvester's formula: with eigenvalues l1 > l2, f(A) = (f(l1) (A - l2) - f(l2) (A - l1)) / (l1 - l2), for
    f(l) = e^{lt} and f(l) = (e^{lt} - 1) / l (expm1, and t at l = 0).
    """
    tr = A[..., 0, 0] + A[..., 1, 1]
    det = A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
    half = 0.5 * (A[..., 0, 0] - A[..., 1, 1])
    root = np.sqrt(half * half + A[..., 0, 1] * A[..., 1, 0])  # > 0: the off-diagonal entries are positive
    # the eigenvalue of larger magnitude without cancellation, the other as det / it (their product)
    l1 = 0.5 * tr + np.where(tr < 0.0, -root, root)
    l2 = det / l1
    t = np.asarray(t, dtype=float)
    eye = np.eye(2)
    over = np.errstate(over="ignore")  # a current beyond the runaway one: the temperatures grow without bound

    def phi(lam):
        x = lam * t
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(lam == 0.0, t, np.expm1(x) / np.where(lam == 0.0, 1.0, lam))

    d = (l1 - l2)[..., None, None]
    B1, B2 = A - l2[..., None, None] * eye, A - l1[..., None, None] * eye
    with over:
        expo = (np.exp(l1 * t)[..., None, None] * B1 - np.exp(l2 * t)[..., None, None] * B2) / d
        integral = (phi(l1)[..., None, None] * B1 - phi(l2)[..., None, None] * B2) / d
    return expo, integral


def step_response(params: MotorThermal, current, times, initial=None, ambient: float = DEFAULT_AMBIENT) -> np.ndarray:
    """Closed-form temperatures [degC] (len(times), 2) = (T_w, T_h) of one motor at a constant ``current`` [A].

    ``times`` [s] (N,) from the start, ``initial`` (T_w, T_h) [degC] at t = 0 (default: both at ``ambient``). The
    network of the module docstring with R(T_w), solved exactly (x(t) = e^{At} x0 + int e^{As} ds b).
    """
    a = params.check_ambient(ambient)
    x0 = np.array([a, a]) if initial is None else np.asarray(initial, dtype=float).reshape(2)
    t = np.asarray(times, dtype=float).reshape(-1)
    A, b = params.system(float(current), a)
    expo, integral = _propagator(np.broadcast_to(A, t.shape + (2, 2)), t)
    return expo @ x0 + integral @ b


class ThermalNetwork:
    """The two-node networks of the three motors (module docstring), their state and its sampled update.

    ``params``: :class:`MotorThermal` (default: the data file's); ``ambient`` [degC] (default 25, inside the
    motors' rated range). The state starts at ambient: ``winding_temperature`` and ``housing_temperature`` [degC]
    (3,) (copies). :meth:`advance` steps it by one sample; :meth:`set_temperatures` and :meth:`reset` set it.
    """

    def __init__(self, params: MotorThermal | None = None, ambient: float = DEFAULT_AMBIENT) -> None:
        if params is not None and not isinstance(params, MotorThermal):
            raise TypeError(f"params must be a MotorThermal (load_motor_thermal()), got {type(params).__name__}")
        self.params = params if params is not None else load_motor_thermal()
        self.ambient = self.params.check_ambient(ambient)
        p = self.params
        # the state is the rise over ambient (exactly 0 stays 0); R(T) = r0 + r1 (T - T_a)
        self._r0 = float(p.winding_resistance(self.ambient))
        self._r1 = p.resistance * p.alpha
        self._cache: dict[float, tuple[float, ...]] = {}
        self.reset()

    def reset(self) -> None:
        """Winding and housing at ambient (a motor that has rested long)."""
        self._tw = [0.0] * 3  # rises over ambient [K], plain floats: the 1 kHz path is three scalar updates
        self._th = [0.0] * 3

    def set_temperatures(self, winding, housing=None) -> None:
        """Set the state [degC] (3,) each (``housing`` default: the winding's); winding >= housing >= ambient is a
        reachable state (a heated motor), anything else is accepted but not one the network reaches."""
        tw = as_vec3(winding, "winding", "single", bound=1e3, unit="degC").tolist()
        th = tw if housing is None else as_vec3(housing, "housing", "single", bound=1e3, unit="degC").tolist()
        self._tw, self._th = [x - self.ambient for x in tw], [x - self.ambient for x in th]

    @property
    def winding_temperature(self) -> np.ndarray:
        """Winding temperatures T_w [degC] (3,) (a copy)."""
        return np.array(self._tw) + self.ambient

    @property
    def housing_temperature(self) -> np.ndarray:
        """Housing temperatures T_h [degC] (3,) (a copy)."""
        return np.array(self._th) + self.ambient

    def _coefficients(self, dt: float) -> tuple[float, ...]:
        """Phi (4 entries) and the power's gains (2) of one sample of length dt, for the rises over ambient (cached
        for the last few dt, each checked once)."""
        c = self._cache.get(dt)
        if c is None:
            dt = as_positive_float(dt, "dt", "s")
            A, _ = self.params.system(0.0, self.ambient)
            expo, integral = _propagator(A, dt)
            cw = self.params.winding_capacity
            c = (float(expo[0, 0]), float(expo[0, 1]), float(expo[1, 0]), float(expo[1, 1]),
                 float(integral[0, 0] / cw), float(integral[1, 0] / cw))  # power's gains to the rises of T_w, T_h
            if len(self._cache) >= 8:
                self._cache.clear()
            self._cache[dt] = c
        return c

    def _sample(self, dt: float) -> list[tuple[float, float, float]]:
        """Per motor, (free, c1, c2) of the next sample of ``dt`` [s]: the winding's rise over ambient at its end
        without current [K], and the coefficients of its power P = c1 I^2 + c2 I^4 (the module docstring's midpoint rule:
        P = I^2 R((T_w + T_w,end) / 2), T_w,end predicted with R(T_w))."""
        a00, a01, _, _, gw, _ = self._coefficients(dt)
        r0, r1 = self._r0, self._r1
        out = []
        for tw, th in zip(self._tw, self._th):
            free = a00 * tw + a01 * th
            out.append((free, r0 + 0.5 * r1 * (tw + free), 0.5 * r1 * gw * (r0 + r1 * tw)))
        return out

    def power(self, current, dt: float) -> np.ndarray:
        """Copper loss [W] (3,) of the currents ``current`` [A] (3,) held over the next sample of ``dt`` [s]."""
        i2 = np.square(np.asarray(current, dtype=float))
        return np.array([x * (c1 + c2 * x) for x, (_, c1, c2) in zip(i2.tolist(), self._sample(dt))])

    def advance(self, current, dt: float) -> None:
        """Step the state by one sample of ``dt`` [s] with the currents [A] (3,) held (module docstring; unchecked:
        a 1 kHz path)."""
        a00, a01, a10, a11, gw, gh = self._coefficients(dt)
        r0, r1 = self._r0, self._r1
        cur = current.tolist() if isinstance(current, np.ndarray) else current
        tws, ths = [], []
        for i, tw, th in zip(cur, self._tw, self._th):  # _sample's formulas, inlined
            free = a00 * tw + a01 * th
            i2 = i * i
            p = i2 * (r0 + 0.5 * r1 * (tw + free) + 0.5 * r1 * gw * (r0 + r1 * tw) * i2)
            tws.append(free + gw * p)
            ths.append(a10 * tw + a11 * th + gh * p)
        self._tw, self._th = tws, ths

    def time_to(self, temperature: float, current: float, horizon: float = 1e5) -> float:
        """Time [s] for the winding of a motor starting at ambient to reach ``temperature`` [degC] at a constant
        ``current`` [A], from the closed form (:func:`step_response`; the rise is monotonic); inf if it never does
        within ``horizon`` [s]."""
        def tw(t):
            return float(step_response(self.params, current, [t], ambient=self.ambient)[0, 0]) - temperature

        if tw(0.0) >= 0.0:
            return 0.0
        lo, hi = 0.0, 1e-3
        while tw(hi) < 0.0:  # bracket by doubling (no overflow of the exponentials beyond twice the root)
            lo, hi = hi, 2.0 * hi
            if lo > horizon:
                return math.inf
        for _ in range(200):  # bisection to the float resolution of the bracket
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            lo, hi = (mid, hi) if tw(mid) < 0.0 else (lo, mid)
        return hi


class ThermalLimit:
    """The thermal torque limit of the three motors (module docstring): peaks pass while the winding is cool.

    ``device``: the :class:`phantom_pin.device.Device` whose conversion gives the currents (default: the data
    file's); ``params``: :class:`MotorThermal` (default: the data file's); ``ambient`` [degC]; ``approach_time``
    [s]. Use ``tau = limit(tau_cmd, dt)`` once per sample (torques on theta [N m] (3,), dt [s]): it returns the
    allowed torque (the command clipped per motor to :meth:`bound`) and advances the network with it. Or, for a
    saturation that clips several evaluations within one sample, ``bound(dt)`` then ``advance(tau_applied, dt)``.

    ``winding_temperature`` [degC] (3,), ``network`` (the :class:`ThermalNetwork`), ``limited`` (3,) bool (whether
    the last call cut the command), ``sustained_torque`` [N m] (3,) on theta (what the winding holds at its maximum
    indefinitely at this ambient), ``peak_torque`` [N m] (3,).
    """

    def __init__(self, device: Device | None = None, params: MotorThermal | None = None,
                 ambient: float = DEFAULT_AMBIENT, approach_time: float = DEFAULT_APPROACH_TIME) -> None:
        if device is not None and not isinstance(device, Device):
            raise TypeError(f"device must be a phantom_pin.device.Device or None, got {type(device).__name__}")
        self.device = device if device is not None else Device()
        self.network = ThermalNetwork(params, ambient)
        self.params = self.network.params
        self.approach_time = as_positive_float(approach_time, "approach_time", "s")
        self._amp = 1.0 / np.abs(np.array(self.device.torque_per_ampere))  # |I| = |tau| / (r k_t)
        self.peak_torque = np.array(self.device.actuation.peak_torque)
        self._peak, self._amp_list = self.peak_torque.tolist(), self._amp.tolist()
        self.sustained_torque = self.params.max_continuous_current(self.network.ambient) / self._amp
        self._rise_max = self.params.max_winding_temperature - self.network.ambient
        self._decay_dt: float | None = None
        self.limited = np.zeros(3, dtype=bool)
        #: The sample period [s] :meth:`allowed` bounds the torque over (its owner, a saturation, sets it).
        self.dt = 1e-3

    @classmethod
    def from_data(cls, data: DeviceData | None = None, actuation: Actuation | None = None,
                  ambient: float = DEFAULT_AMBIENT, approach_time: float = DEFAULT_APPROACH_TIME) -> "ThermalLimit":
        """The limit of the data file's motors (``data``, default the packaged file) on ``actuation``'s drives
        (default: the same file's, phantom_description.actuation.load_actuation), default calibration."""
        device = Device(actuation if actuation is not None else load_actuation(data))
        return cls(device, load_motor_thermal(data), ambient, approach_time)

    @property
    def winding_temperature(self) -> np.ndarray:
        """Modelled winding temperatures [degC] (3,) (a copy)."""
        return self.network.winding_temperature

    @property
    def ambient(self) -> float:
        return self.network.ambient

    def reset(self) -> None:
        """The motors back at ambient (the network's :meth:`ThermalNetwork.reset`)."""
        self.network.reset()
        self.limited = np.zeros(3, dtype=bool)

    def currents(self, tau) -> np.ndarray:
        """|I| [A] (3,) the motors draw for the torques ``tau`` on theta (Device.torque_to_current, unsigned)."""
        return np.abs(tau) * self._amp

    def bound(self, dt: float) -> np.ndarray:
        """The largest |torque| [N m] on theta (3,) allowed over the next sample of ``dt`` [s] (module docstring):
        min(peak, r_i k_t I_allowed), I_allowed from the barrier on the one-sample prediction. No state change."""
        net = self.network
        a00, a01, _, _, gw, _ = net._coefficients(dt)
        if dt != self._decay_dt:
            self._decay = math.exp(-dt / self.approach_time)
            self._decay_dt = dt
        t_max, decay, r0, r1 = self._rise_max, self._decay, net._r0, net._r1  # rises over ambient, as the state
        out = []
        for tw, th, peak, amp in zip(net._tw, net._th, self._peak, self._amp_list):
            free = a00 * tw + a01 * th  # ThermalNetwork._sample's formulas, inlined (a 1 kHz path)
            p = (t_max - decay * (t_max - tw) - free) / gw  # the largest power the barrier allows
            if p <= 0.0:
                out.append(0.0)
                continue
            c1, c2 = r0 + 0.5 * r1 * (tw + free), 0.5 * r1 * gw * (r0 + r1 * tw)
            i2 = 2.0 * p / (c1 + math.sqrt(c1 * c1 + 4.0 * c2 * p))  # the root of c1 I^2 + c2 I^4 = p
            out.append(min(peak, math.sqrt(i2) / amp))
        return np.array(out)

    def advance(self, tau, dt: float) -> None:
        """Heat the network over one sample of ``dt`` [s] with the applied torques ``tau`` [N m] (3,) held."""
        t = tau.tolist() if isinstance(tau, np.ndarray) else tau
        self.network.advance([abs(x) * a for x, a in zip(t, self._amp_list)], dt)

    # -- as the one saturation's limit (phantom_pin.control.Saturation, TorqueLimit) ---------------------------------
    name = "thermal"

    def allowed(self, t: float, command) -> np.ndarray:
        """The torque [N m] (3,) allowed at the sample at ``t`` [s] for ``command`` (3,), asked once per sample by
        phantom_pin.control.Saturation: first the heat of what the previous sample let through, clip(previous
        command, its bound), held over the time since it (k dt - (k - 1) dt counts as one ``dt``; no heat when
        ``t`` is not later: a restarted loop), then the bound over the next ``dt`` (:attr:`dt`, the sample period,
        1 ms unless the owner sets it). The windings' hottest temperature so far is kept for :meth:`note`."""
        t = float(t)
        last = getattr(self, "_t_last", None)
        if last is not None and t > last:
            elapsed = t - last
            if abs(elapsed - self.dt) <= 1e-9 * self.dt:  # k dt - (k - 1) dt: one sample, not a new duration
                elapsed = self.dt
            self.advance(self._applied, elapsed)
        self._t_last = t
        b = self.bound(self.dt)
        self._applied = np.clip(np.asarray(command, dtype=float), -b, b)  # what the saturation applies
        self.hottest = np.maximum(getattr(self, "hottest", self.winding_temperature), self.winding_temperature)
        return b

    def compiled_limit(self, dt: float, sampled: bool):
        """This limit as the compiled plant runs it (phantom_pin.fast.plant.thermal_limit: the coefficients of one
        sample of :attr:`dt`, the network's and the limit's state, written back at the end of the run), or why not: it
        must be asked at the samples only (``sampled``) of a run whose period ``dt`` [s] is its own :attr:`dt` (the
        Python path integrates any time between calls)."""
        from .fast import plant

        if not sampled:
            return ("the thermal limit heats over the time between the calls: compiled only when it is asked at the "
                    "samples (zero_order_hold=True)")
        if not abs(float(dt) - self.dt) <= 1e-10 * self.dt:
            return f"the thermal limit's dt = {self.dt:g} s is not the run's dt = {dt:g} s"
        net = self.network
        coefficients = net._coefficients(self.dt)
        decay = math.exp(-self.dt / self.approach_time)
        hottest = getattr(self, "hottest", None)
        state = {"tw": list(net._tw), "th": list(net._th), "t_last": getattr(self, "_t_last", None),
                 "applied": getattr(self, "_applied", None), "hottest": hottest}
        return plant.thermal_limit(coefficients, net._r0, net._r1, decay, self._rise_max, net.ambient, self.dt,
                                   self._peak, self._amp_list, state, self._from_compiled, owner=self)

    def _from_compiled(self, state: dict) -> None:
        """The compiled run's final state written back (as :meth:`allowed` would have left it)."""
        self.network._tw, self.network._th = list(state["tw"]), list(state["th"])
        if state["t_last"] is not None:
            self._t_last, self._applied = state["t_last"], state["applied"]
            self._decay, self._decay_dt = math.exp(-self.dt / self.approach_time), self.dt
        if state["hottest"] is not None:
            self.hottest = state["hottest"]

    def note(self) -> str:
        """The saturation warning's words on the windings: the hottest so far and the present temperatures."""
        return (f"windings up to {getattr(self, 'hottest', self.winding_temperature).round(2).tolist()} degC (windings "
                f"at {self.winding_temperature.round(2).tolist()} degC)")

    def __call__(self, tau, dt: float) -> np.ndarray:
        """Allowed torques [N m] (3,) for the command ``tau`` (3,) over the next ``dt`` [s]; advances the network."""
        tau = np.asarray(tau, dtype=float)
        b = self.bound(dt)
        out = np.clip(tau, -b, b)
        self.limited = np.abs(tau) > b
        self.advance(out, dt)
        return out


def resolve_limit(limit, thermal: ThermalLimit | None, data: DeviceData | None, actuation: Actuation | None, dt: float,
                  name: str = "limit", none_ok: bool = False):
    """The torque limit a saturation applies, and its thermal limiter: ``(limit, thermal)``.

    ``limit``: one of :data:`LIMITS`, a torque limit object (phantom_pin.control.TorqueLimit) or, with ``none_ok``,
    None; ``thermal`` a :class:`ThermalLimit`, given only with ``limit="thermal"``. For "thermal" the limiter is
    ``thermal`` or a new one on ``actuation``'s drives and ``data``'s motors (25 degC ambient, at ambient), its bound
    computed over one sample of ``dt`` [s], and it is returned as both; otherwise ``(limit, None)``. Errors name the
    argument as ``name`` (simulate: ``motor_limit``; MotorSaturation: ``limit``)."""
    if isinstance(limit, str) and limit not in LIMITS:
        other = ", a torque limit object or None" if none_ok else ""
        raise ValueError(f"{name} must be one of {LIMITS}{other}, got {limit!r}")
    if thermal is not None and not isinstance(thermal, ThermalLimit):
        raise TypeError(f"thermal must be a phantom_pin.thermal.ThermalLimit or None, got {type(thermal).__name__}")
    if thermal is not None and limit != "thermal":
        raise ValueError(f"thermal= is the limiter of {name}='thermal', got it with {name}={limit!r}")
    if not (isinstance(limit, str) and limit == "thermal"):
        return limit, None
    limiter = thermal if thermal is not None else ThermalLimit.from_data(data, actuation)
    limiter.dt = as_positive_float(dt, "dt", "s")  # its bound holds over one sample
    return limiter, limiter

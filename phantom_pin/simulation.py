"""Fixed-step simulation of the Premium 1.5 in the paper's theta: a plant with stops, motor limits, encoders.

The plant (generalised forces on theta, N m; docs/conventions.md):

    (M(theta) + D_r) ddtheta + C dtheta + N = sat(tau_cmd) + tau_stop + J_p^T F_tool - tau_f(dtheta)

- ``M, C, N``: ``model.fast`` (Pinocchio, phantom_pin.model); ``tau_f``: Table 2's friction (``friction=``,
  phantom_pin.friction: the plant receives -tau_f), or any friction law ``tau_f(theta, dtheta)`` of the true state;
- ``D_r``: reflected rotor inertia diag(r_i^2 J_rotor), only with ``rotor_inertia=True``. The default plant is
  Table 2 as published (as the URDF): Table 2 does not contain the rotors (docs/control.md gives the evidence);
- ``sat``: per-motor saturation at the continuous or peak torque through the capstans
  (phantom_description.actuation, ``motor_limit=``), at the thermal limit (``motor_limit="thermal"``,
  phantom_pin.thermal: the peak while the modelled windings are cool, cut back smoothly so that they never exceed
  their maximum; the bound computed once per sample ``dt``, the windings heated by each sample's applied torque,
  result.winding_temperature), or at what a limit object allows (phantom_pin.control.TorqueLimit, asked once per
  sample): phantom_pin.control.Saturation, the one MotorSaturation uses too; every clip is recorded in the result
  and warned once at the end of the run
  (:class:`phantom_description.actuation.SaturationWarning`);
- ``tau_stop``: joint stops (:class:`JointStops`, on by default) at the model's theta limits (per joint, theta3
  included) and at its parallelogram limits (on theta2 - theta3): stiff damped contacts that push, never pull;
- ``F_tool``: a force on the tool point in {s} [N] (``tool_force=``), constant or ``F(t, theta, dtheta)`` of the
  true state, entering as J_p^T F (phantom_pin.model).

The controller ``tau(t, theta, dtheta)`` sees the true state, or with ``encoder=True`` the angles rounded to the
encoder quantum (phantom_description.actuation) and, with ``velocity_estimate="backward_difference"``, the
velocity (theta_seen[k] - theta_seen[k-1]) / dt (at k = 0: dtheta0). ``zero_order_hold=True`` samples it once per
``dt`` and holds it (a 1 kHz loop at dt = 1 ms); ``substeps`` integrates the plant with dt / substeps.

Integrators (``method``):

- ``"rk4"`` (default): classical Runge-Kutta, global error O(h^4) for smooth right-hand sides (the stops' and the
  saturation's kinks lower it locally). Not symplectic: energy of a passive run drifts, by O(h^4).
- ``"semi_implicit_euler"``: dtheta_{n+1} = dtheta_n + h ddtheta(theta_n, dtheta_n); theta_{n+1} = theta_n +
  h dtheta_{n+1}. First order; the scheme of a 1 kHz control loop. Under a zero-order-hold controller it moves
  the held torque's effect half a step earlier (theta_{n+1} gains h^2 ddtheta, not h^2 ddtheta / 2), which cancels
  most of the hold's half-sample lag: with one step per sample a sampled wall looks far more stable than it is
  (docs/control.md); use substeps or:
- ``"moreau_midpoint"``: theta_m = theta_n + h/2 dtheta_n; dtheta_{n+1} = dtheta_n + h ddtheta(theta_m,
  dtheta_n); theta_{n+1} = theta_m + h/2 dtheta_{n+1} (Moreau's midpoint time stepping: drift, kick, drift).
  A held torque moves theta by h^2 ddtheta / 2 per step from rest, as in the continuous plant (no half-step
  lead); second order for forces of theta alone, first order overall (the kick takes the velocity-dependent
  forces, Coriolis and friction, at dtheta_n). Like semi-implicit Euler it takes the stick-slip friction's impulse
  at the velocity level; its energy bookkeeping evaluates the powers at (theta_m, dtheta_n).

Energy bookkeeping (:class:`SimulationResult`): the works of the motors, of the tool force and of the stops on the
arm, the energy friction took out, and the stops' dissipation are integrated alongside the state (same stages,
same weights), so E(t) + V_stop(t) - E(0) - V_stop(0) = W_motor + W_tool - D_friction - D_stop closes to the
integrator's error (tests/test_plant.py).

Two paths run this plant (``simulate(engine=...)``): the compiled plant (phantom_pin.fast.plant: one numba loop for
the run, the built-in controllers of phantom_pin.control included) and the Python path of this module, the reference
it is held to (tests/test_compiled_plant.py); :func:`simulate_batch` runs many plants in one call
(docs/performance.md).
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from phantom_description.actuation import Actuation, load_actuation
from phantom_description.checks import (
    MAX_BATCH_STATES,
    MAX_FORCE,
    as_bool,
    as_nonnegative_float,
    as_positive_float,
    as_torque_command,
    as_vec3,
)
from phantom_description.errors import ArgumentTypeError, SaturationWarning

from .control import Controller, MotorLimit, Saturation, controller_name
from .errors import FrictionWarning, JointLimitWarning, SimulationDiverged
from .fast import plant
from .friction import Stiction, friction_mode
from .model import PhantomModel
from .thermal import LIMITS, ThermalLimit, resolve_limit

__all__ = ["SimulationResult", "BatchResult", "JointStops", "simulate", "simulate_batch", "energy", "METHODS",
           "VELOCITY_ESTIMATES", "MAX_STEPS", "MAX_BATCH_SAMPLES", "ENGINES"]

METHODS = ("rk4", "semi_implicit_euler", "moreau_midpoint")
#: ``simulate(engine=...)``: "auto" (compiled when everything in the run is representable, Python otherwise),
#: "compiled" (an error naming what is not), "python" (the reference path).
ENGINES = ("auto", "compiled", "python")
VELOCITY_ESTIMATES = ("exact", "backward_difference")
#: Most steps of one simulate() call (1000 s at 1 kHz; the result holds about 30 floats per step, 240 MB);
#: steps times substeps is bounded by 10 x MAX_STEPS.
MAX_STEPS = 1_000_000
#: Most samples of one simulate_batch call, runs x (duration / dt + 1): phantom_description.checks.MAX_BATCH_STATES,
#: the bound of every batch of the package (its record holds about 100 bytes per sample: 1 GB at the bound).
MAX_BATCH_SAMPLES = MAX_BATCH_STATES
_F64 = np.dtype(float)
_WORK = ("motor", "tool", "stops", "friction", "stop_dissipation")


@dataclass(frozen=True)
class JointStops:
    """Joint stops as stiff damped contacts (a modelling choice: the device's stops are not published).

    On each limit with penetration p > 0 (theta_i beyond its limit, or theta2 - theta3 beyond the
    parallelogram's) the stop pushes back with f = max(0, k p + b min(1, p / skin) p_dot): it never pulls,
    and the damping grows over the first ``skin`` [rad] of penetration so that f is continuous at contact
    (a force jump there would cost RK4 an O(h) error per impact). Its potential is 1/2 k p^2 and it dissipates
    (f - k p) p_dot >= 0 (b_eff p_dot^2 while it pushes; all of the released spring energy while clamped at 0).

    Defaults: ``stiffness`` k = 100 N m/rad holds the peak motor torque on theta3 (1.44 N m) within 14 mrad
    (0.8 deg) and gravity (< 0.08 N m) within 0.8 mrad; with M33 = 9.3e-4 kg m^2 its frequency is 330 rad/s
    (0.33 rad per 1 ms step, inside RK4's and semi-implicit Euler's stability). ``damping`` b = 0.3 N m s/rad:
    damping ratio 0.5 on theta3, 0.3 on theta2 (restitution about 0.2-0.4). ``skin`` 0.5 mrad, below the
    penetration of an impact (mrad) and about the static penetration under gravity.
    """

    stiffness: float = 100.0
    damping: float = 0.3
    skin: float = 5e-4

    def __post_init__(self) -> None:
        as_positive_float(self.stiffness, "JointStops.stiffness", "N m/rad")
        as_nonnegative_float(self.damping, "JointStops.damping", unit="N m s/rad")
        as_positive_float(self.skin, "JointStops.skin", "rad")

    def evaluate(self, theta, dtheta, theta_limits, parallelogram_limits) -> tuple[np.ndarray, float, float]:
        """(tau_stop (3,) [N m], stop potential [J], stop dissipation rate [W]) at (theta, dtheta) (unchecked)."""
        k, b, skin = self.stiffness, self.damping, self.skin
        tau = np.zeros(3)
        V = 0.0
        D = 0.0
        # (penetration, its rate, generalised direction) of every active stop
        for i in range(3):
            lo, hi = theta_limits[i]
            if theta[i] > hi:
                p, pd, s = theta[i] - hi, dtheta[i], -1.0
            elif theta[i] < lo:
                p, pd, s = lo - theta[i], -dtheta[i], 1.0
            else:
                continue
            f = max(0.0, k * p + b * min(1.0, p / skin) * pd)
            tau[i] += s * f
            V += 0.5 * k * p * p
            D += (f - k * p) * pd
        d, dd = theta[1] - theta[2], dtheta[1] - dtheta[2]
        lo, hi = parallelogram_limits
        if d > hi or d < lo:
            if d > hi:
                p, pd, s = d - hi, dd, -1.0
            else:
                p, pd, s = lo - d, -dd, 1.0
            f = max(0.0, k * p + b * min(1.0, p / skin) * pd)
            tau[1] += s * f  # generalised force of a force on theta2 - theta3: (0, 1, -1) f
            tau[2] -= s * f
            V += 0.5 * k * p * p
            D += (f - k * p) * pd
        return tau, V, D


@dataclass(frozen=True)
class SimulationResult:
    """A simulated run, every array sampled at ``times`` (n+1,) [s].

    ``theta``, ``dtheta`` (n+1, 3) [rad, rad/s]: the true state; ``tau`` (n+1, 3) [N m]: the motor torque applied
    (after saturation; for continuous-time RK4 the stages see it at their own times); ``tau_command``: what the
    controller asked for; ``saturated`` (n+1, 3) bool: which motors were clipped; ``theta_measured``,
    ``dtheta_measured``: what the controller saw; ``tool_force`` (n+1, 3) [N] in {s}; ``stop_torque`` (n+1, 3)
    [N m]; ``stop_potential`` (n+1,) [J]; ``work``: cumulative works [J], (n+1,) each: ``motor`` (sat(tau) .
    dtheta), ``tool`` (F . p_dot), ``stops`` (tau_stop . dtheta), ``friction`` (energy friction took out,
    tau_f . dtheta) and ``stop_dissipation`` (energy the stops took out). ``winding_temperature`` (n+1, 3) [degC]:
    the modelled motor windings at each sample (``motor_limit="thermal"``; else None). ``path``: which ran,
    ``"compiled"`` (phantom_pin.fast.plant) or ``"python"``, and ``path_note`` why. Unpacks as
    ``times, theta, dtheta``.
    """

    times: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    tau: np.ndarray
    tau_command: np.ndarray | None = None
    saturated: np.ndarray | None = None
    theta_measured: np.ndarray | None = None
    dtheta_measured: np.ndarray | None = None
    tool_force: np.ndarray | None = None
    stop_torque: np.ndarray | None = None
    stop_potential: np.ndarray | None = None
    work: dict = field(default_factory=dict)
    winding_temperature: np.ndarray | None = None
    path: str = "python"
    path_note: str = ""

    def __iter__(self):  # times, theta, dtheta = simulate(...)
        return iter((self.times, self.theta, self.dtheta))

    @property
    def saturation_count(self) -> np.ndarray:
        """Number of samples at which each motor was clipped, (3,) int."""
        return np.zeros(3, dtype=int) if self.saturated is None else np.count_nonzero(self.saturated, axis=0)


@dataclass(frozen=True)
class BatchResult:
    """Many runs of one duration and dt (:func:`simulate_batch`), every array sampled at ``times`` (n+1,) [s].

    Per run i (first axis, N runs): ``theta``, ``dtheta`` (N, n+1, 3) [rad, rad/s] the true state; ``tau`` (N, n+1, 3)
    [N m] the motor torque applied; ``saturated`` (N, n+1, 3) bool; ``tool_point`` (N, n+1, 3) [m] the true tool point
    in {s} (eq. 4); ``diverged`` (N,) bool and ``diverged_at`` (N,) [s] (NaN if not; a diverged run's records are NaN
    from the step that diverged on, or wholly on the Python path, which does not keep them; its time there is the
    one its error names, to 6 digits); ``path`` and
    ``path_note`` (N,) as :class:`SimulationResult`'s.
    """

    times: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    tau: np.ndarray
    saturated: np.ndarray
    tool_point: np.ndarray
    diverged: np.ndarray
    diverged_at: np.ndarray
    path: tuple
    path_note: tuple

    def __len__(self) -> int:
        return self.theta.shape[0]

    @property
    def saturation_count(self) -> np.ndarray:
        """Number of samples at which each motor was clipped, (N, 3) int."""
        return np.count_nonzero(self.saturated, axis=1)


def _torque_function(tau) -> Callable[[float, np.ndarray, np.ndarray], np.ndarray]:
    if tau is None:
        zero = np.zeros(3)
        return lambda t, th, dth: zero
    if callable(tau):
        who = controller_name(tau)

        def f(t, th, dth):  # the controller gets copies: writing into them cannot change the integrator's state
            out = tau(t, th.copy(), dth.copy())
            if type(out) is not np.ndarray or out.dtype != _F64 or out.shape != (3,):
                out = as_torque_command(out, f"tau (the controller {who}) at t = {t:.6g} s")
            if not np.isfinite(out).all():
                raise ValueError(f"tau (the controller {who}) returned a non-finite torque {out.tolist()} N m at t = "
                                 f"{t:.6g} s (wrap it in MotorSaturation to apply zero torque instead, as on a motor)")
            return out
        return f
    const = PhantomModel._vec(tau, "tau")
    return lambda t, th, dth: const


def _force_function(force) -> Callable[[float, np.ndarray, np.ndarray], np.ndarray] | None:
    if force is None:
        return None
    if callable(force):
        who = controller_name(force)

        def f(t, th, dth):
            return as_vec3(force(t, th.copy(), dth.copy()), f"tool_force ({who}) at t = {t:.6g} s", "single",
                           bound=MAX_FORCE, unit="N")
        return f
    const = PhantomModel._vec(force, "tool_force")
    return lambda t, th, dth: const


def _stops_arg(stops) -> JointStops | None:
    if isinstance(stops, JointStops):
        return stops
    if stops is None:
        return None
    try:
        return JointStops() if as_bool(stops, "stops") else None
    except ArgumentTypeError:
        raise ArgumentTypeError(f"stops must be True, False or a JointStops, got {type(stops).__name__} "
                                f"{stops!r}") from None


def simulate(model: PhantomModel, theta0, dtheta0, duration: float, dt: float, tau=None, friction=False,
             method: str = "rk4", zero_order_hold: bool = False, *, stops=True, motor_limit: str | None = "peak",
             tool_force=None, encoder: bool = False, velocity_estimate: str = "exact", rotor_inertia: bool = False,
             substeps: int = 1, actuation: Actuation | None = None,
             thermal: ThermalLimit | None = None, engine: str = "auto") -> SimulationResult:
    """Integrate the plant of the module docstring from (theta0, dtheta0) for ``duration`` [s].

    ``tau``: None (passive), a constant (3,) [N m] or a controller ``tau(t, theta, dtheta) -> (3,)`` (e.g. from
    phantom_pin.control), evaluated at every stage (continuous-time law) or, with ``zero_order_hold=True``, once per
    ``dt`` and held. ``friction``: False, True (eq. 11 with sgn), 'smooth' (tanh, docs/friction.md), a
    :class:`phantom_pin.friction.Stiction` (stick-slip; needs method='semi_implicit_euler' or 'moreau_midpoint') or
    a friction law of the true state, a callable ``tau_f(theta, dtheta) -> (3,)`` [N m] with the sign of eq. (15)
    (what the motors must add; e.g. the Stribeck devices of phantom_pin.identification.friction_models), evaluated
    at every stage.
    ``stops``: True (default :class:`JointStops`), False, or a :class:`JointStops`. ``motor_limit``: 'peak'
    (default, stall torque), 'continuous' (nominal torque), 'thermal' (phantom_pin.thermal, module docstring), a
    :class:`phantom_pin.control.TorqueLimit` (asked once per sample) or None (no saturation); ``thermal``: the
    :class:`phantom_pin.thermal.ThermalLimit` of 'thermal' (default: a new one on ``actuation``'s drives at 25 degC
    ambient, starting at ambient; a given one is advanced in place, so a run can continue where another ended).
    ``tool_force``: None, a
    constant (3,) [N] in {s}, or ``F(t, theta, dtheta)``. ``encoder``: the controller sees quantised angles.
    ``velocity_estimate``: 'exact' or 'backward_difference' (needs ``zero_order_hold``). ``rotor_inertia``: add
    the reflected rotor inertia. ``substeps``: plant steps per ``dt``. ``actuation``: the drives (default: the
    data file's, :func:`phantom_description.actuation.load_actuation`). ``dt`` [s] must divide ``duration``.

    ``engine``: ``"auto"`` (default) runs the compiled plant (phantom_pin.fast.plant, the extra ``fast``) when
    everything in the run is representable there: the model's backend compiles, ``tau`` is None, a constant or a
    built-in controller of phantom_pin.control (gravity and friction compensation, wall, spring, computed torque,
    their sums, MotorSaturation with the peak, continuous or thermal limit, ComputationDelay), ``tool_force`` is None
    or constant, ``friction`` is not a function and ``motor_limit`` is a string or None; anything else (a Python
    function as ``tau``, ``tool_force`` or ``friction``, a limit object of your own) runs on the Python path, the
    reference (docs/performance.md). ``"python"`` forces it;
    ``"compiled"`` raises ValueError naming what is not representable. ``result.path`` says which ran and
    ``result.path_note`` why. Both give the same run to rounding (tests/test_compiled_plant.py); warnings are the
    same, given at the end of the run (a MotorSaturation's, due at its first clip, too, with the text it had then).
    """
    r = _prepare(model, theta0, dtheta0, duration, dt, tau, friction, method, zero_order_hold, stops, motor_limit,
                 tool_force, encoder, velocity_estimate, rotor_inertia, substeps, actuation, thermal, engine)
    out, owed, path, why = _run(r, engine)
    for message, category in owed:  # what the controller's saturations would have warned during the run
        warnings.warn(message, category, stacklevel=2)
    if isinstance(out, SimulationDiverged):
        raise out
    sat, mode, stop = r.sat, r.mode, r.stop
    theta, dtheta, taus, cmds, saturated, th_meas, dth_meas, work, winding, stop_tau, stop_V, forces, times = out

    if stop is None and model.limits != "ignore" and not np.all(model.within_limits(theta)):
        k = int(np.flatnonzero(~model.within_limits(theta))[0])
        warnings.warn(f"simulated trajectory leaves the joint limits at t = {times[k]:.6g} s (joint stops are "
                      f"off: stops=False)", JointLimitWarning, stacklevel=2)
    if sat is not None and sat.saturated:
        sat.warn_once(stacklevel=2)
    if mode:
        model.friction_model.check_speed(dtheta, smooth=mode == 2, stacklevel=2)
    return SimulationResult(times, theta, dtheta, taus, tau_command=cmds, saturated=saturated, theta_measured=th_meas,
                            dtheta_measured=dth_meas, tool_force=forces, stop_torque=stop_tau,
                            stop_potential=stop_V, work={name: work[:, i] for i, name in enumerate(_WORK)},
                            winding_temperature=winding, path=path, path_note=why)


@dataclass
class _Prepared:
    """simulate's arguments checked and converted (what both paths run)."""

    model: PhantomModel
    theta0: np.ndarray
    dtheta0: np.ndarray
    n: int
    dt: float
    method: str
    zero_order_hold: bool
    substeps: int
    stiction: Stiction | None
    mode: int
    stop: JointStops | None
    tau: object
    torque: Callable
    tool_force: object
    force: Callable | None
    encoder: bool
    velocity_estimate: str
    rotor_inertia: bool
    act: Actuation
    therm: ThermalLimit | None
    sat: Saturation | None
    friction_law: Callable | None = None


def _prepare(model, theta0, dtheta0, duration, dt, tau, friction, method, zero_order_hold, stops, motor_limit,
             tool_force, encoder, velocity_estimate, rotor_inertia, substeps, actuation, thermal,
             engine) -> _Prepared:
    """Every argument of :func:`simulate` checked (its errors), before anything runs."""
    if not isinstance(model, PhantomModel):
        raise TypeError(f"model must be a PhantomModel (phantom_pin.load()), got {type(model).__name__}")
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    for name, v in (("duration", duration), ("dt", dt)):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise ArgumentTypeError(f"{name} must be a number of seconds, got {type(v).__name__} {v!r}")
    if not isinstance(engine, str) or engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    as_bool(zero_order_hold, "zero_order_hold")
    as_bool(encoder, "encoder")  # a string such as 'no' is not False
    as_bool(rotor_inertia, "rotor_inertia")
    if not isinstance(velocity_estimate, str) or velocity_estimate not in VELOCITY_ESTIMATES:
        raise ValueError(f"velocity_estimate must be one of {VELOCITY_ESTIMATES}, got {velocity_estimate!r}")
    if velocity_estimate == "backward_difference" and not zero_order_hold:
        raise ValueError("velocity_estimate='backward_difference' needs zero_order_hold=True (a sampled controller)")
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
        raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
    if actuation is not None and not isinstance(actuation, Actuation):
        raise TypeError(f"actuation must be a phantom_description.actuation.Actuation, got {type(actuation).__name__}")
    duration, dt = float(duration), float(dt)
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be a positive finite time step [s], got {dt!r}")
    if not (np.isfinite(duration) and duration >= 0.0):
        raise ValueError(f"duration must be a non-negative finite time [s], got {duration!r}")
    steps = duration / dt
    if not steps <= MAX_STEPS:  # checked before any allocation
        raise ValueError(f"duration / dt = {duration:g} s / {dt:g} s = {steps:.3g} steps, more than {MAX_STEPS} "
                         f"(phantom_pin.simulation.MAX_STEPS): simulate in pieces or use a larger dt")
    n = int(round(steps))
    if n * int(substeps) > 10 * MAX_STEPS:
        raise ValueError(f"{n} steps x {int(substeps)} substeps is more than {10 * MAX_STEPS} dynamics evaluations "
                         f"(phantom_pin.simulation.MAX_STEPS)")
    if abs(n * dt - duration) > 1e-9 * max(duration, dt):
        raise ValueError(f"dt = {dt} s does not divide duration = {duration} s")
    theta0 = model._vec(theta0, "theta0")
    dtheta0 = model._vec(dtheta0, "dtheta0")
    model.check_limits(theta0)
    stiction = friction if isinstance(friction, Stiction) else None
    if stiction is not None and method == "rk4":
        raise ValueError("friction=Stiction(...) is solved as a velocity-level impulse: it needs "
                         "method='semi_implicit_euler' or 'moreau_midpoint'")
    law = friction if stiction is None and callable(friction) else None
    mode = 0 if stiction is not None or law is not None else friction_mode(friction)
    stop = _stops_arg(stops)
    torque = _torque_function(tau)
    force = _force_function(tool_force)
    act = actuation if actuation is not None else load_actuation(model.device_data)
    motor_limit, therm = resolve_limit(motor_limit, thermal, model.device_data, act, dt, "motor_limit", none_ok=True)
    try:
        sat = None if motor_limit is None else Saturation(motor_limit, act, warn=False, where="result.saturated")
    except ArgumentTypeError:
        raise ArgumentTypeError(f"motor_limit must be one of {LIMITS}, a torque limit object (a method allowed(t, "
                        f"command)) or None, got {type(motor_limit).__name__}") from None
    return _Prepared(model, theta0, dtheta0, n, dt, method, bool(zero_order_hold), int(substeps), stiction, mode, stop,
                     tau, torque, tool_force, force, as_bool(encoder, "encoder"), velocity_estimate,
                     as_bool(rotor_inertia, "rotor_inertia"), act, therm, sat, law)


def _run(r: _Prepared, engine: str):
    """One prepared run on the compiled plant if it can, else on the Python path: (records, warnings owed, path,
    why); records are a SimulationDiverged when the compiled run diverged (raised after the owed warnings)."""
    model, theta0, dtheta0, n, dt, method = r.model, r.theta0, r.dtheta0, r.n, r.dt, r.method
    zero_order_hold, substeps, stiction, mode, stop = r.zero_order_hold, r.substeps, r.stiction, r.mode, r.stop
    tau, torque, tool_force, force, encoder = r.tau, r.torque, r.tool_force, r.force, r.encoder
    velocity_estimate, rotor_inertia, act, therm, sat = r.velocity_estimate, r.rotor_inertia, r.act, r.therm, r.sat
    plan, why = (None, "engine='python'") if engine == "python" else _compiled_plan(
        model, theta0, dtheta0, n, dt, method, zero_order_hold, substeps, stiction, mode, stop, tau, tool_force,
        encoder, velocity_estimate, rotor_inertia, sat, act, r.friction_law)
    if plan is None and engine == "compiled":
        raise ValueError(f"engine='compiled' cannot run this simulation: {why}")
    out, owed = None, []
    if plan is not None:
        out, owed = _compiled_run(plan, n, dt)
        if isinstance(out, SimulationDiverged):
            return out, owed, "compiled", ""
        if isinstance(out, tuple) and isinstance(out[0], str):  # handed back: the Python path runs (and raises)
            if engine == "compiled" and not out[1]:
                raise ValueError(f"engine='compiled' cannot run this simulation: {out[0]}")
            why, out = out[0], None
    if out is None:
        out = _python_run(model, theta0, dtheta0, n, dt, method, zero_order_hold, substeps, stiction, mode, stop,
                          torque, force, sat, act, therm, encoder, velocity_estimate, rotor_inertia, r.friction_law)
        path = "python"
    else:
        path = "compiled"
        why = "the compiled plant (phantom_pin.fast.plant)"
    return out, owed, path, why


@dataclass
class _Plan:
    case: plant.Case
    sat: Saturation | None
    tool_force: np.ndarray | None


def _stateful_owners(law: plant.Law) -> list:
    """The Python objects with a state that a law's nodes carry (each may appear once in a run)."""
    out = []
    if law.owner is not None:
        out.append(law.owner)
    if law.limit is not None and law.limit.thermal is not None:
        out.append(law.limit.owner)
    for c in law.children:
        out += _stateful_owners(c)
    return out


def _compiled_plan(model, theta0, dtheta0, n, dt, method, zero_order_hold, substeps, stiction, mode, stop, tau,
                   tool_force, encoder, velocity_estimate, rotor_inertia, sat, act,
                   friction_law=None) -> tuple[_Plan | None, str]:
    """The run as numbers for the compiled plant (phantom_pin.fast.plant.Case), or (None, why not)."""
    if friction_law is not None:
        return None, "friction is a Python function tau_f(theta, dtheta): the Python path calls it"
    try:
        constants = model.backend.compiled_constants()
    except ValueError as e:  # its text: "this model's backend does not compile: why"
        return None, str(e)
    if callable(tool_force):
        return None, "tool_force is a function F(t, theta, dtheta): the Python path calls it"
    if tau is None:
        law = plant.constant(np.zeros(3))
    elif isinstance(tau, Controller):
        law = tau.compiled_law(dt, bool(zero_order_hold))
    elif callable(tau):
        return None, f"tau is a Python callable ({type(tau).__name__}): the Python path calls it"
    else:
        law = plant.constant(PhantomModel._vec(tau, "tau"))
    if isinstance(law, str):
        return None, law
    limit = None
    if sat is not None:
        to_limit = getattr(sat.limit, "compiled_limit", None)
        if to_limit is None:
            return None, f"motor_limit {type(sat.limit).__name__} is a Python object (its allowed(t, command))"
        limit = to_limit(dt, True)  # the plant's saturation asks it once per sample
        if isinstance(limit, str):
            return None, f"motor_limit: {limit}"
    owners = _stateful_owners(law) + ([limit.owner] if limit is not None and limit.thermal is not None else [])
    if len({id(x) for x in owners}) != len(owners):
        return None, "one stateful object (a MotorSaturation, ComputationDelay or thermal limit) appears twice"
    m = METHODS.index(method)
    rows = plant.reference_rows(n, dt, int(substeps), m, bool(zero_order_hold))
    if rows > plant.MAX_REFERENCE_ROWS and any(x.reference is not None for x in _nodes(law)):
        return None, (f"the computed torque's reference would be tabulated at {rows} times, more than "
                      f"{plant.MAX_REFERENCE_ROWS} (phantom_pin.fast.plant.MAX_REFERENCE_ROWS)")
    F = None if tool_force is None else PhantomModel._vec(tool_force, "tool_force")
    case = plant.Case(
        constants=constants, theta0=theta0, dtheta0=dtheta0, law=law, method=m,
        zero_order_hold=bool(zero_order_hold), substeps=int(substeps), friction=mode,
        stiction=None if stiction is None else (stiction.coulomb, stiction.static, stiction.viscous,
                                                stiction.stick_speed, stiction.iterations),
        stops=None if stop is None else (stop.stiffness, stop.damping, stop.skin), tool_force=F,
        quantum=np.array(act.encoder_quantum) if encoder else None,
        backward=velocity_estimate == "backward_difference",
        rotor=np.array(act.reflected_rotor_inertia) if rotor_inertia else None, limit=limit)
    return _Plan(case, sat, F), ""


def _nodes(law: plant.Law) -> list:
    out = [law]
    for c in law.children:
        out += _nodes(c)
    return out


def _compiled_run(plan: _Plan, n: int, dt: float):
    """Run the plan in the compiled plant: (the records as _python_run returns them, the warnings owed), or
    (SimulationDiverged, owed), or ((why, bad_torque), []) when the run is handed back to the Python path (nothing
    written back)."""
    rec = plant.run([plan.case], n, dt, full=True)
    mod = plant.module()
    status = int(rec.status[0])
    if status == mod.ST_UNSUPPORTED:
        return ("the compiled plant handed the run back (a thermal limit asked over another interval than its "
                "sample)", False), []
    if status == mod.ST_BAD_TORQUE:
        return ("the controller returned a non-finite torque (the Python path reports it)", True), []
    owed = plant.finish(plan.case, rec, 0)
    sat = plan.sat
    if sat is not None:
        r = plant.read_record(rec.plant_state[0])
        sat.count, sat.calls, sat.first_time, sat.last_time = r["count"], r["calls"], r["first_time"], r["last_time"]
        sat.first_allowed, sat.peak_command, sat.last_saturated = r["first_allowed"], r["peak_command"], \
            r["last_saturated"]
        sat.lowest_allowed = r["lowest_allowed"] if sat._stateful else None
        sat.allowed = sat.limit.torque if isinstance(sat.limit, MotorLimit) else r["allowed"]
    if status == mod.ST_DIVERGED:
        return SimulationDiverged(f"simulation diverged at t = {rec.info[0, 0]:.6g} s (reduce dt = {dt:g} s)"), owed
    times = dt * np.arange(n + 1)
    forces = np.zeros((n + 1, 3)) if plan.tool_force is None else np.tile(plan.tool_force, (n + 1, 1))
    winding = None if rec.winding is None else rec.winding[0]
    return (rec.theta[0], rec.dtheta[0], rec.tau[0], rec.command[0], rec.saturated[0], rec.theta_measured[0],
            rec.dtheta_measured[0], rec.work[0], winding, rec.stop_torque[0], rec.stop_potential[0], forces,
            times), owed


def _python_run(model, theta0, dtheta0, n, dt, method, zero_order_hold, substeps, stiction, mode, stop, torque,
                force, sat, act, therm, encoder, velocity_estimate, rotor_inertia, law=None) -> tuple:
    """The Python path of :func:`simulate` (the reference the compiled plant is held to): its records."""
    fast = model.fast
    lim = np.array(model.theta_limits)
    plim = np.array(model.parallelogram_limits)
    rotor = np.array(act.reflected_rotor_inertia) if rotor_inertia else None
    h = dt / int(substeps)
    m = int(substeps)

    def fric(th, dth):
        if stiction is not None:
            return stiction.viscous * dth  # the dry part is the step's impulse (phantom_pin.friction)
        if law is not None:
            out = np.asarray(law(th, dth), dtype=float)
            if out.shape != (3,) or not np.all(np.isfinite(out)):
                raise ValueError(f"friction(theta, dtheta) must return a finite torque [N m] of shape (3,), got {out!r}")
            return out
        if mode == 0:
            return None
        return fast.friction(dth, smooth=mode == 2)

    def deriv(t, th, dth, u):
        """ddtheta and the powers (motor, tool, stops, friction, stop dissipation) at one stage."""
        total = u
        p_tool = p_stop = d_stop = 0.0
        if stop is not None:
            ts, _, d_stop = stop.evaluate(th, dth, lim, plim)
            total = total + ts
            p_stop = float(ts @ dth)
        if force is not None:
            _, Jp = fast.tool_point_jacobian(th)
            tt = Jp.T @ force(t, th, dth)
            total = total + tt
            p_tool = float(tt @ dth)
        f = fric(th, dth)
        p_f = 0.0
        if f is not None:
            total = total - f
            p_f = float(f @ dth)
        if rotor is None and stiction is None:
            a = fast.forward_dynamics(th, dth, total, False)
            M = None
        else:
            M = fast.mass_matrix(th)
            if rotor is not None:
                M = M + np.diag(rotor)
            a = np.linalg.solve(M, total - fast.nonlinear_effects(th, dth))
        return a, np.array((float(u @ dth), p_tool, p_stop, p_f, d_stop)), M

    def command(t, th_seen, dth_seen, sample=False):
        """(command, applied, clipped) at a sample (recorded by the saturation), or between samples (not)."""
        cmd = torque(t, th_seen, dth_seen)
        if sat is None:
            return cmd, cmd, None
        if sample:
            return cmd, sat.apply(t, cmd), sat.last_saturated
        return cmd, sat.clip(cmd), None

    def seen(th, dth, prev_seen):
        ths = act.quantize_unchecked(th) if encoder else th
        if velocity_estimate == "backward_difference":
            return ths, (dtheta0.copy() if prev_seen is None else (ths - prev_seen) / dt)
        return ths, dth

    theta = np.empty((n + 1, 3))
    dtheta = np.empty((n + 1, 3))
    taus = np.empty((n + 1, 3))
    cmds = np.empty((n + 1, 3))
    saturated = np.zeros((n + 1, 3), dtype=bool)
    th_meas = np.empty((n + 1, 3))
    dth_meas = np.empty((n + 1, 3))
    work = np.zeros((n + 1, len(_WORK)))
    winding = np.empty((n + 1, 3)) if therm is not None else None
    theta[0], dtheta[0] = theta0, dtheta0
    th, dth = theta0.copy(), dtheta0.copy()
    W = np.zeros(len(_WORK))
    prev = None
    for k in range(n + 1):
        t = k * dt
        ths, dths = seen(th, dth, prev)
        prev = ths
        th_meas[k], dth_meas[k] = ths, dths
        cmds[k], taus[k], clipped = command(t, ths, dths, sample=True)
        if clipped is not None:
            saturated[k] = clipped
        if therm is not None:  # before this sample's heat: the limit heats with it when it is asked at the next one
            winding[k] = therm.winding_temperature
        if k == n:
            break
        for j in range(m):
            ts = t + j * h
            if method == "rk4":
                if zero_order_hold:
                    u1 = u2 = u3 = u4 = taus[k]
                else:
                    u1 = taus[k] if j == 0 else command(ts, *seen(th, dth, None))[1]
                a1, P1, _ = deriv(ts, th, dth, u1)
                th2, dth2 = th + 0.5 * h * dth, dth + 0.5 * h * a1
                if not zero_order_hold:
                    u2 = command(ts + 0.5 * h, *seen(th2, dth2, None))[1]
                a2, P2, _ = deriv(ts + 0.5 * h, th2, dth2, u2)
                th3, dth3 = th + 0.5 * h * dth2, dth + 0.5 * h * a2
                if not zero_order_hold:
                    u3 = command(ts + 0.5 * h, *seen(th3, dth3, None))[1]
                a3, P3, _ = deriv(ts + 0.5 * h, th3, dth3, u3)
                th4, dth4 = th + h * dth3, dth + h * a3
                if not zero_order_hold:
                    u4 = command(ts + h, *seen(th4, dth4, None))[1]
                a4, P4, _ = deriv(ts + h, th4, dth4, u4)
                th = th + h / 6.0 * (dth + 2.0 * dth2 + 2.0 * dth3 + dth4)
                dth = dth + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
                W = W + h / 6.0 * (P1 + 2.0 * P2 + 2.0 * P3 + P4)
            else:
                half = 0.5 * h if method == "moreau_midpoint" else 0.0
                thm = th + half * dth  # Moreau's midpoint scheme drifts half a step first
                u = taus[k] if (zero_order_hold or j == 0) else command(ts, *seen(thm, dth, None))[1]
                a, P, M = deriv(ts + half, thm, dth, u)
                if stiction is None:
                    dth = dth + h * a
                else:
                    Minv = np.linalg.inv(M)
                    v_free = dth + h * a
                    lam = stiction.impulse(Minv, v_free, dth, h)
                    dth = v_free + Minv @ lam
                    P[3] -= float(lam @ dth) / h  # dry friction's dissipation, -lambda . v / h >= 0
                th = thm + (h - half) * dth
                W = W + h * P
            if not (np.all(np.isfinite(th)) and np.all(np.isfinite(dth))):
                raise SimulationDiverged(f"simulation diverged at t = {ts + h:.6g} s (reduce dt = {dt:g} s)")
        theta[k + 1], dtheta[k + 1] = th, dth
        work[k + 1] = W
    times = dt * np.arange(n + 1)

    stop_tau = np.zeros((n + 1, 3))
    stop_V = np.zeros(n + 1)
    if stop is not None:
        for k in range(n + 1):
            stop_tau[k], stop_V[k], _ = stop.evaluate(theta[k], dtheta[k], lim, plim)
    forces = np.zeros((n + 1, 3))
    if force is not None:
        for k in range(n + 1):
            forces[k] = force(times[k], theta[k], dtheta[k])

    return theta, dtheta, taus, cmds, saturated, th_meas, dth_meas, work, winding, stop_tau, stop_V, forces, times


def _per_run(value, name: str, is_one) -> list | None:
    """``value`` as a list of per-run values if it is a sequence of them (a list or tuple, or an array of rows),
    else None (one value for every run); ``is_one(value)`` tells a single value from a sequence."""
    if is_one(value):
        return None
    if isinstance(value, np.ndarray):
        if value.ndim == 2 and value.shape[1] == 3:
            return list(value)
        raise ValueError(f"{name} must be one value (3,) or one row (3,) per run (N, 3), got shape {value.shape}")
    if isinstance(value, (list, tuple)):
        return list(value)
    return None


def _one_vector(x) -> bool:
    """Whether ``x`` is one value for every run (None, a function or controller, one (3,) vector), not N of them."""
    if x is None or callable(x):
        return True
    if isinstance(x, np.ndarray):
        return x.ndim <= 1
    if isinstance(x, (list, tuple)):
        return all(isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) for v in x)
    return True


def simulate_batch(model, theta0, dtheta0, duration: float, dt: float, tau=None, friction=False, method="rk4",
                   zero_order_hold: bool = False, *, stops=True, motor_limit: str | None = "peak", tool_force=None,
                   encoder: bool = False, velocity_estimate: str = "exact", rotor_inertia: bool = False,
                   substeps=1, actuation: Actuation | None = None, num_threads: int = 1,
                   engine: str = "auto") -> BatchResult:
    """N runs of :func:`simulate`'s plant (eq. 7 with the stops, saturation, friction of eq. 11 and the tool force of
    the module docstring), one duration and dt, in one call: the batch form for studies.

    Per run (give a sequence of N values, or one value for all): ``model`` (the plant: a PhantomModel, e.g.
    phantom_pin.perturbation.load_perturbed's), ``theta0`` and ``dtheta0`` ((3,) or (N, 3)), ``tau`` (None, a
    constant (3,) or (N, 3), a controller, or a list of N of those: a controller with a state, a MotorSaturation or a
    ComputationDelay, must be one per run), ``friction`` (False, True, 'smooth', a Stiction, or a list), ``method``,
    ``substeps``, ``tool_force`` (None, a constant (3,) or (N, 3), or a list). The rest as simulate's, for all runs.
    Runs x (duration / dt + 1) is at most :data:`MAX_BATCH_SAMPLES` (phantom_description.checks.MAX_BATCH_STATES).

    Every run that the compiled plant can run (simulate's ``engine`` rule) runs there, all in one compiled call, in
    ``num_threads`` threads (chunks of runs: the loop releases the GIL); the others on the Python path, one after
    the other. Each run's results are simulate's (tests/test_compiled_plant.py). A diverged run does not raise: it
    is marked in ``diverged`` (:class:`BatchResult`). Warnings are summed up over the batch, one per kind (motor
    saturation, controllers' saturations, joint limits left with the stops off, friction's dissipative range).
    """
    from .fast.kernels import as_num_threads

    threads = as_num_threads(num_threads)
    if not isinstance(engine, str) or engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    per = {
        "model": _per_run(model, "model", lambda x: isinstance(x, PhantomModel)),
        "theta0": _per_run(theta0, "theta0", _one_vector),
        "dtheta0": _per_run(dtheta0, "dtheta0", _one_vector),
        "tau": _per_run(tau, "tau", _one_vector),
        "friction": _per_run(friction, "friction", lambda x: not isinstance(x, (list, tuple))),
        "method": _per_run(method, "method", lambda x: isinstance(x, str)),
        "substeps": _per_run(substeps, "substeps", lambda x: not isinstance(x, (list, tuple, np.ndarray))),
        "tool_force": _per_run(tool_force, "tool_force", _one_vector),
    }
    sizes = {k: len(v) for k, v in per.items() if v is not None}
    if len(set(sizes.values())) > 1:
        raise ValueError(f"the per-run arguments must have the same length, got {sizes}")
    N = next(iter(sizes.values()), 1)
    if N < 1:
        raise ValueError("simulate_batch needs at least one run (the per-run arguments are empty)")
    one = {"model": model, "theta0": theta0, "dtheta0": dtheta0, "tau": tau, "friction": friction, "method": method,
           "substeps": substeps, "tool_force": tool_force}

    def arg(name, i):
        v = per[name]
        return one[name] if v is None else v[i]

    runs = []
    drives: dict[int, Actuation] = {}  # each plant's drives, read from its data file once in this call
    for i in range(N):
        pl = arg("model", i)
        act = actuation
        if act is None and isinstance(pl, PhantomModel):
            key = id(pl.device_data)
            act = drives[key] = drives[key] if key in drives else load_actuation(pl.device_data)
        r = _prepare(pl, arg("theta0", i), arg("dtheta0", i), duration, dt, arg("tau", i),
                     arg("friction", i), arg("method", i), zero_order_hold, stops, motor_limit, arg("tool_force", i),
                     encoder, velocity_estimate, rotor_inertia, arg("substeps", i), act, None, engine)
        if i == 0 and N * (r.n + 1) > MAX_BATCH_SAMPLES:
            raise ValueError(f"{N} runs x {r.n + 1} samples is more than {MAX_BATCH_SAMPLES} "
                             f"(phantom_pin.simulation.MAX_BATCH_SAMPLES): split the batch")
        runs.append(r)
    n, dt = runs[0].n, runs[0].dt
    if per["tau"] is None and N > 1 and isinstance(tau, Controller):
        law = tau.compiled_law(dt, bool(zero_order_hold))
        if not isinstance(law, str) and _stateful_owners(law):
            raise ValueError("tau holds a controller with a state (a MotorSaturation, ComputationDelay or thermal "
                             "limit): give one per run, a list of N controllers")
    plans, notes = [], [""] * N
    for i, r in enumerate(runs):
        plan, why = (None, "engine='python'") if engine == "python" else _compiled_plan(
            r.model, r.theta0, r.dtheta0, n, dt, r.method, r.zero_order_hold, r.substeps, r.stiction, r.mode,
            r.stop, r.tau, r.tool_force, r.encoder, r.velocity_estimate, r.rotor_inertia, r.sat, r.act, r.friction_law)
        if plan is None and engine == "compiled":
            raise ValueError(f"engine='compiled' cannot run run {i} of the batch: {why}")
        plans.append(plan)
        notes[i] = why
    owner_run: dict[int, int] = {}  # a controller with a state carries one run's state: it cannot be in two
    for i, plan in enumerate(plans):
        for x in [] if plan is None else _stateful_owners(plan.case.law):
            j = owner_run.setdefault(id(x), i)
            if j != i:
                raise ValueError(f"runs {j} and {i} share one {type(x).__name__} (a controller with a state): give "
                                 f"one per run, a list of N different controllers")
    shape = (N, n + 1, 3)
    theta, dtheta, taus = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
    saturated, tool = np.zeros(shape, dtype=bool), np.full(shape, np.nan)
    diverged_at = np.full(N, np.nan)
    diverged = np.zeros(N, dtype=bool)
    paths = ["python"] * N
    owed: list = []
    compiled = [i for i in range(N) if plans[i] is not None]
    python = [i for i in range(N) if plans[i] is None]
    if compiled:
        mod = plant.module()
        rec = plant.run([plans[i].case for i in compiled], n, dt, full=False, tool_point=True, num_threads=threads)
        for j, i in enumerate(compiled):
            status = int(rec.status[j])
            if status in (mod.ST_UNSUPPORTED, mod.ST_BAD_TORQUE):
                if engine == "compiled" and status == mod.ST_UNSUPPORTED:
                    raise ValueError(f"engine='compiled' cannot run run {i} of the batch: a thermal limit asked over "
                                     f"another interval than its sample")
                python.append(i)
                notes[i] = "the compiled plant handed the run back"
                continue
            owed += plant.finish(plans[i].case, rec, j)
            theta[i], dtheta[i], taus[i] = rec.theta[j], rec.dtheta[j], rec.tau[j]
            saturated[i], tool[i] = rec.saturated[j], rec.tool_point[j]
            paths[i], notes[i] = "compiled", "the compiled plant (phantom_pin.fast.plant)"
            if status == mod.ST_DIVERGED:
                k = int(rec.info[j, 1])
                diverged[i], diverged_at[i] = True, rec.info[j, 0]
                for a in (theta, dtheta, taus, tool):
                    a[i, k + 1:] = np.nan
    caught: list = []
    for i in sorted(python):
        r = runs[i]
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            try:
                out = _python_run(r.model, r.theta0, r.dtheta0, n, dt, r.method, r.zero_order_hold, r.substeps,
                                  r.stiction, r.mode, r.stop, r.torque, r.force, r.sat, r.act, r.therm, r.encoder,
                                  r.velocity_estimate, r.rotor_inertia, r.friction_law)
            except SimulationDiverged as e:
                found = re.search(r"at t = (\S+) s", str(e))
                diverged[i], diverged_at[i] = True, float(found.group(1)) if found else np.inf
                out = None
        caught += [(str(x.message), x.category) for x in w]
        paths[i] = "python"
        if out is not None:
            theta[i], dtheta[i], taus[i], saturated[i] = out[0], out[1], out[2], out[4]
            tp = r.model.fast.tool_point
            tool[i] = [tp(x) for x in out[0]]
    # the warnings, summed up over the batch (simulate's, one per kind)
    sat_runs = [i for i in range(N) if runs[i].sat is not None and saturated[i].any()]
    if sat_runs:
        warnings.warn(f"motor torque saturated in {len(sat_runs)} of {N} runs (first: run {sat_runs[0]}; recorded "
                      f"in result.saturated)", SaturationWarning, stacklevel=2)
    ctrl = owed + caught
    if ctrl:
        warnings.warn(f"the runs' controllers warned {len(ctrl)} times, first: {ctrl[0][0]}", ctrl[0][1],
                      stacklevel=2)
    left = [i for i in range(N) if runs[i].stop is None and runs[i].model.limits != "ignore" and not diverged[i]
            and not np.all(runs[i].model.within_limits(theta[i]))]
    if left:
        warnings.warn(f"simulated trajectories leave the joint limits in {len(left)} of {N} runs (first: run "
                      f"{left[0]}; joint stops are off: stops=False)", JointLimitWarning, stacklevel=2)
    fast_runs = []
    for i in range(N):
        r = runs[i]
        if r.mode and not diverged[i]:
            fm = r.model.friction_model
            limit = fm.smooth_dissipative_speed if r.mode == 2 else fm.dissipative_speed
            if np.any(np.abs(dtheta[i]) > limit):
                fast_runs.append(i)
    if fast_runs:
        warnings.warn(f"joint speed outside the range where the identified friction is dissipative in "
                      f"{len(fast_runs)} of {N} runs (first: run {fast_runs[0]}; docs/friction.md)", FrictionWarning,
                      stacklevel=2)
    return BatchResult(dt * np.arange(n + 1), theta, dtheta, taus, saturated, tool, diverged, diverged_at,
                       tuple(paths), tuple(notes))


def energy(model: PhantomModel, theta, dtheta, rotor_inertia: bool = False,
           actuation: Actuation | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic and potential energy [J] along a trajectory, arrays (N, 3) -> two (N,) arrays.

    Kinetic 0.5 dtheta^T M dtheta (crba; plus 0.5 sum r_i^2 J_rotor dtheta_i^2 with ``rotor_inertia``);
    potential m_total g z_com (centerOfMass), as model.kinetic_energy / model.potential_energy, without
    limit checks (trajectories may leave them). The stops' potential is ``SimulationResult.stop_potential``.
    """
    theta = model._batch(theta, "theta")
    dtheta = model._batch(dtheta, "dtheta")
    if theta.shape != dtheta.shape:
        raise ValueError(f"theta and dtheta must have the same shape, got {theta.shape}, {dtheta.shape}")
    f = model.fast
    kin = np.array([f.kinetic_energy(a, b) for a, b in zip(theta, dtheta)])
    if rotor_inertia:
        act = actuation if actuation is not None else load_actuation(model.device_data)
        kin = kin + 0.5 * np.sum(act.reflected_rotor_inertia * dtheta**2, axis=1)
    pot = np.array([f.potential_energy(a) for a in theta])
    return kin, pot

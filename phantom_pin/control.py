"""Controllers of the Premium 1.5 in the paper's theta: compensation, force rendering, tracking, saturation.

Every controller is an object built from a model (:func:`phantom_pin.load`, the controller's own model, which
need not be the plant's) and called as ``tau = c(t, theta, dtheta)``: time [s], theta [rad] (theta3 absolute),
dtheta [rad/s], float arrays (3,), returning the generalised torque on theta [N m] (3,) (docs/conventions.md).
So a controller plugs into ``phantom_pin.simulation.simulate(..., tau=c)`` and into a user's own 1 kHz loop;
calls use ``model.fast`` (no argument checks: the constructor checks everything once). ``c1 + c2`` is their sum.

Force rendering maps a tool force F in {s} [N] to tau = J_p^T F with J_p = J_v - [p]x J_w the translational
Jacobian of the tool point (phantom_pin.model; the v rows of J^s alone are the velocity of the body point
at the origin of {s}, not of the tool point).

Saturation: one :class:`Saturation` (per motor: each theta_i has its own motor; clip, record, warning) serves the
plant (phantom_pin.simulation.simulate's ``motor_limit=``) and :class:`MotorSaturation` (a controller clipped so, as
in a user's 1 kHz loop). Its limit is asked once per sample for the torque it allows: the data file's continuous or
peak torque through the capstan (:class:`MotorLimit`, phantom_description.actuation), or any object with a method
``allowed(t, command) -> (3,)`` [N m on theta] and a ``name`` (a thermal limit that integrates the heat of what it
lets through, clip(command, allowed), plugs in so).

The compiled plant (phantom_pin.fast.plant, the extra ``fast``): every built-in controller, their sums, the saturation
with a :class:`MotorLimit` or the thermal limit, and the computation delay describe themselves as numbers
(:meth:`Controller.compiled_law`), so that ``simulate`` runs them compiled end to end; a controller of your own (any
callable, or a subclass with its own ``__call__``) runs on the Python path, as it always has.
"""

from __future__ import annotations

import math
import warnings
from typing import Callable, Protocol

import numpy as np

from phantom_description.actuation import LIMIT_KINDS, Actuation, load_actuation, saturate
from phantom_description.checks import (
    as_nonnegative_float,
    as_per_joint,
    as_positive_float,
    as_torque_command,
    as_unit_vector,
    as_vec3,
)
from phantom_description.errors import ArgumentTypeError, SaturationWarning

from .errors import CommandNotFiniteWarning
from .fast import plant
from .friction import friction_torque
from .model import PhantomModel
from .thermal import ThermalLimit, resolve_limit

__all__ = [
    "Controller",
    "Sum",
    "GravityCompensation",
    "FrictionCompensation",
    "VirtualWall",
    "Spring",
    "ComputedTorque",
    "MotorLimit",
    "MotorSaturation",
    "Saturation",
    "TorqueLimit",
    "ComputationDelay",
    "VISCOUS_MODES",
]

VISCOUS_MODES = ("dissipative", "identified", "none")


#: Largest accepted stiffness [N/m] and damping [N s/m] of a wall or spring (haptic walls are below 1e5 N/m; beyond
#: these a unit is wrong, and k x penetration would overflow to inf, then NaN).
MAX_STIFFNESS = 1e9
MAX_DAMPING = 1e6
_F64 = np.dtype(float)


def _rounded(a) -> list:
    """Values rounded to 4 decimals for a message (Python's round: numpy's overflows beyond 1e304)."""
    return [round(float(x), 4) for x in np.ravel(a)]


def controller_name(c) -> str:
    """How errors and warnings name a controller: its class, or a function's qualified name."""
    if isinstance(c, Controller):
        return type(c).__name__
    return getattr(c, "__qualname__", None) or type(c).__name__


def _check_model(model) -> PhantomModel:
    if not isinstance(model, PhantomModel):
        raise TypeError(f"model must be a PhantomModel (phantom_pin.load()), got {type(model).__name__}")
    return model


def _constants(model: PhantomModel) -> np.ndarray | str:
    """The model's constant vector for the compiled plant (phantom_pin.fast.backend), or why there is none."""
    try:
        return model.backend.compiled_constants()
    except ValueError as e:
        return f"its model's backend does not compile ({e})"


def _own_call(c, cls) -> str | None:
    """Why ``c`` (an instance of ``cls`` or of a subclass) is not ``cls``'s own law, or None if it is."""
    if type(c) is cls:
        return None
    return f"{type(c).__name__} is a subclass of {cls.__name__} (its __call__ is Python's to run)"


class Controller:
    """Base class: ``tau = c(t, theta, dtheta)`` [N m on theta]; ``c1 + c2`` sums controllers."""

    def __call__(self, t: float, theta: np.ndarray, dtheta: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def __add__(self, other) -> "Sum":
        if not isinstance(other, Controller):
            return NotImplemented
        return Sum(self, other)

    def __radd__(self, other) -> "Controller":  # sum([c1, c2, ...]) starts from 0
        if isinstance(other, (int, float)) and other == 0:
            return self
        return NotImplemented

    def compiled_law(self, dt: float, sampled: bool) -> plant.Law | str:
        """This controller as the compiled plant runs it (a :class:`phantom_pin.fast.plant.Law`: its parameters as
        numbers), or a sentence saying why it cannot run there, for a run of sample period ``dt`` [s] in which it is
        called only at the samples (``sampled``, the zero-order hold) or at an integrator's stages too. The base
        class's answer: a controller's own ``__call__`` is Python, and runs on the Python path."""
        return f"{type(self).__name__} is a Python controller (its own __call__)"


class Sum(Controller):
    """The sum of controllers (``c1 + c2``); ``terms`` holds them flat, in order."""

    def __init__(self, *terms: Controller) -> None:
        flat: list[Controller] = []
        for c in terms:
            if not isinstance(c, Controller):
                raise TypeError(f"Sum terms must be Controllers, got {type(c).__name__}")
            flat.extend(c.terms if isinstance(c, Sum) else (c,))
        self.terms = tuple(flat)

    def __call__(self, t, theta, dtheta):
        out = self.terms[0](t, theta, dtheta)
        for c in self.terms[1:]:
            out = out + c(t, theta, dtheta)
        return out

    def __repr__(self) -> str:
        return " + ".join(type(c).__name__ for c in self.terms)

    def compiled_law(self, dt, sampled):
        why = _own_call(self, Sum)
        if why:
            return why
        laws = []
        for i, c in enumerate(self.terms):
            law = c.compiled_law(dt, sampled)
            if isinstance(law, str):
                return f"term {i} of the sum: {law}"
            laws.append(law)
        return plant.total(laws)


class GravityCompensation(Controller):
    """tau = N(theta) of eq. (7) of the controller's model (it holds the arm if the model is the plant)."""

    def __init__(self, model: PhantomModel) -> None:
        self.model = _check_model(model)
        self._g = model.fast.gravity

    def __call__(self, t, theta, dtheta):
        return self._g(theta)

    def compiled_law(self, dt, sampled):
        c = _own_call(self, GravityCompensation) or _constants(self.model)
        return c if isinstance(c, str) else plant.gravity(c)


class FrictionCompensation(Controller):
    """Table 2's Coulomb + viscous friction (eq. 11) of the controller's model, fed forward: tau = tau_f_hat.

    The Coulomb term must not chatter at rest: by default it is the smooth pi_fc tanh(dtheta / velocity_scale)
    (``velocity_scale`` [rad/s], default the model's, 0.05 rad/s); with ``deadband`` [rad/s] it is
    pi_fc sgn(dtheta) for |dtheta_i| > deadband and 0 inside. ``coulomb_gain`` (0..1] compensates a fraction.

    Viscous terms (``viscous``): Table 2's are negative. Fed forward, pi_fv dtheta with pi_fv < 0 is a torque
    against the motion, i.e. damping: it cancels the plant's anti-damping |pi_fv| dtheta (the identified model's
    friction falls with speed) and never injects energy. Leaving it out would leave the plant that anti-damping.
    So ``"dissipative"`` (default) feeds forward min(pi_fv, 0) dtheta: the negative coefficients as identified,
    positive ones (which would inject energy if over-estimated) not at all; ``"identified"`` uses pi_fv as is;
    ``"none"`` omits them. The Coulomb term injects pi_fc |dtheta| at most, what the plant's Coulomb takes out.
    """

    def __init__(self, model: PhantomModel, velocity_scale: float | None = None, deadband: float | None = None,
                 viscous: str = "dissipative", coulomb_gain: float = 1.0) -> None:
        self.model = _check_model(model)
        fm = model.friction_model
        if viscous not in VISCOUS_MODES:
            raise ValueError(f"viscous must be one of {VISCOUS_MODES}, got {viscous!r}")
        if velocity_scale is not None and deadband is not None:
            raise ValueError("give either velocity_scale (smooth tanh) or deadband (sgn outside a deadband), not both")
        self.deadband = None if deadband is None else as_positive_float(deadband, "deadband", "rad/s")
        self.velocity_scale = (fm.velocity_scale if velocity_scale is None
                               else as_positive_float(velocity_scale, "velocity_scale", "rad/s"))
        g = as_nonnegative_float(coulomb_gain, "coulomb_gain", unit="1")
        if g > 1.0:
            raise ValueError(f"coulomb_gain must be in [0, 1] (over-compensation injects energy), got {coulomb_gain!r}")
        self.coulomb = g * np.array(fm.coulomb)
        fv = np.array(fm.viscous)
        self.viscous = {"dissipative": np.minimum(fv, 0.0), "identified": fv, "none": np.zeros(3)}[viscous]
        # the friction law of phantom_pin.friction: tanh (smooth), or sgn outside the deadband
        self._mode, self._deadband = (2, 0.0) if self.deadband is None else (1, self.deadband)

    def __call__(self, t, theta, dtheta):
        return friction_torque(dtheta, self.coulomb, self.viscous, self.velocity_scale, self._mode, self._deadband)

    def compiled_law(self, dt, sampled):
        why = _own_call(self, FrictionCompensation)
        return why or plant.friction_compensation(self.coulomb, self.viscous, self.velocity_scale, self._mode,
                                                  self._deadband)


class VirtualWall(Controller):
    """A wall: the half-space (p - point) . normal < 0, p the tool point, point and unit normal in {s} [m].

    ``normal`` points into free space. Inside, the tool feels F = (stiffness depth - damping v_n) normal with
    depth = -(p - point) . normal > 0 and v_n = p_dot . normal, clamped at zero so the wall never pulls;
    tau = J_p^T F. ``stiffness`` [N/m], ``damping`` [N s/m].
    """

    def __init__(self, model: PhantomModel, point, normal, stiffness: float, damping: float = 0.0) -> None:
        self.model = _check_model(model)
        self.point = as_vec3(point, "point", "single").copy()
        self.normal = as_unit_vector(normal, "normal")
        self.stiffness = as_nonnegative_float(stiffness, "stiffness", maximum=MAX_STIFFNESS, unit="N/m")
        self.damping = as_nonnegative_float(damping, "damping", maximum=MAX_DAMPING, unit="N s/m")
        self._fast = model.fast

    def force(self, theta, dtheta) -> np.ndarray:
        """The wall's force on the tool [N] in {s} (3,) at (theta, dtheta) (unchecked float arrays)."""
        return self._force(*self._fast.tool_point_jacobian(theta), dtheta)

    def _force(self, p, Jp, dtheta):
        depth = -float((p - self.point) @ self.normal)
        if depth <= 0.0:
            return np.zeros(3)
        vn = float((Jp @ dtheta) @ self.normal)
        return max(0.0, self.stiffness * depth - self.damping * vn) * self.normal

    def __call__(self, t, theta, dtheta):
        p, Jp = self._fast.tool_point_jacobian(theta)
        return Jp.T @ self._force(p, Jp, dtheta)

    def compiled_law(self, dt, sampled):
        c = _own_call(self, VirtualWall) or _constants(self.model)
        return c if isinstance(c, str) else plant.wall(c, self.point, self.normal, self.stiffness, self.damping)


class Spring(Controller):
    """A spring (and damper) pulling the tool point to ``anchor`` [m, {s}], or to a line through it.

    F = -stiffness e - damping e_dot, with e = p - anchor (to a point, ``direction=None``) or its part
    perpendicular to the unit ``direction`` (to a line); tau = J_p^T F. ``stiffness`` [N/m], ``damping`` [N s/m].
    """

    def __init__(self, model: PhantomModel, anchor, stiffness: float, damping: float = 0.0, direction=None) -> None:
        self.model = _check_model(model)
        self.anchor = as_vec3(anchor, "anchor", "single").copy()
        self.stiffness = as_nonnegative_float(stiffness, "stiffness", maximum=MAX_STIFFNESS, unit="N/m")
        self.damping = as_nonnegative_float(damping, "damping", maximum=MAX_DAMPING, unit="N s/m")
        self.direction = None if direction is None else as_unit_vector(direction, "direction")
        P = np.eye(3)
        if self.direction is not None:
            P = P - np.outer(self.direction, self.direction)
        self._P = P
        self._fast = model.fast

    def force(self, theta, dtheta) -> np.ndarray:
        """The spring's force on the tool [N] in {s} (3,) (unchecked float arrays)."""
        p, Jp = self._fast.tool_point_jacobian(theta)
        return self._force(p, Jp, dtheta)

    def _force(self, p, Jp, dtheta):
        e = self._P @ (p - self.anchor)
        de = self._P @ (Jp @ dtheta)
        return -self.stiffness * e - self.damping * de

    def __call__(self, t, theta, dtheta):
        p, Jp = self._fast.tool_point_jacobian(theta)
        return Jp.T @ self._force(p, Jp, dtheta)

    def compiled_law(self, dt, sampled):
        c = _own_call(self, Spring) or _constants(self.model)
        return c if isinstance(c, str) else plant.spring(c, self.anchor, self.stiffness, self.damping, self._P)


class ComputedTorque(Controller):
    """Computed torque (inverse dynamics) tracking, eq. (7) of the controller's model:

        tau = M(theta) (ddtheta_d + kd (dtheta_d - dtheta) + kp (theta_d - theta)) + C dtheta + N

    ``reference(t) -> (theta_d, dtheta_d, ddtheta_d)`` [rad, rad/s, rad/s^2]; ``kp`` [1/s^2], ``kd`` [1/s]
    scalars or (3,). With the model equal to the plant (no friction), the error obeys e'' + kd e' + kp e = 0.
    Friction is not included: add a :class:`FrictionCompensation`.
    """

    def __init__(self, model: PhantomModel, reference: Callable[[float], tuple], kp, kd) -> None:
        self.model = _check_model(model)
        if not callable(reference):
            raise TypeError(f"reference must be callable t -> (theta_d, dtheta_d, ddtheta_d), got {type(reference).__name__}")
        self.reference = reference
        self.kp = as_per_joint(kp, "kp", "1/s^2", nonnegative=True)
        self.kd = as_per_joint(kd, "kd", "1/s", nonnegative=True)
        self._fast = model.fast

    def __call__(self, t, theta, dtheta):
        qd, dqd, ddqd = self.reference(t)
        a = ddqd + self.kd * (dqd - dtheta) + self.kp * (qd - theta)
        return self._fast.mass_matrix(theta) @ a + self._fast.nonlinear_effects(theta, dtheta)

    def compiled_law(self, dt, sampled):
        """Compiled with ``reference`` tabulated beforehand at every time the plant will evaluate the law (it is a
        function of t alone: ``reference(t) -> (theta_d, dtheta_d, ddtheta_d)``)."""
        c = _own_call(self, ComputedTorque) or _constants(self.model)
        return c if isinstance(c, str) else plant.computed_torque(c, self.kp, self.kd, self.reference)


class TorqueLimit(Protocol):
    """What a :class:`Saturation` asks once per sample: the torque each motor may give now [N m on theta], (3,).

    ``t`` [s] and the sample's ``command`` [N m on theta] (3,) are given, so that a limit with a state (a thermal
    one) can integrate what it lets through, clip(command, allowed), until the next sample. ``name`` is what the
    saturation's warning calls the limit."""

    name: str

    def allowed(self, t: float, command: np.ndarray) -> np.ndarray: ...  # pragma: no cover


class MotorLimit:
    """The data file's torque limit on theta (phantom_description.actuation): ``kind`` 'peak' (stall torque) or
    'continuous' (nominal torque), times the capstan ratio; ``torque`` (3,) [N m]. The same at every sample."""

    def __init__(self, kind: str = "peak", actuation: Actuation | None = None) -> None:
        if kind not in LIMIT_KINDS:
            raise ValueError(f"limit must be one of {LIMIT_KINDS}, got {kind!r}")
        self.name = self.kind = kind
        self.torque = np.array((actuation or load_actuation()).torque_limit(kind))

    def allowed(self, t: float, command: np.ndarray) -> np.ndarray:
        return self.torque

    def compiled_limit(self, dt: float, sampled: bool) -> plant.Limit | str:
        """This limit as the compiled plant runs it (constant torques)."""
        return plant.constant_limit(self.torque, owner=self)


class Saturation:
    """Per-motor saturation, every clip recorded, warned once: the one of the plant and of :class:`MotorSaturation`.

    ``limit``: 'peak' (default) or 'continuous' (:class:`MotorLimit` of ``actuation``, default the data file's), or a
    :class:`TorqueLimit`. Per sample, :meth:`apply` asks the limit once (``limit.allowed(t, command)``), clips each
    joint torque to [-allowed_i, allowed_i] (phantom_description.actuation.saturate) and records; between samples
    (the stages of an integrator) :meth:`clip` clips to the sample's allowed torque without recording.

    A NaN or infinite command never reaches a motor: that joint gets zero torque, the sample is counted in
    ``nonfinite`` (3,) (``first_nonfinite_time`` [s]) and :class:`phantom_pin.errors.CommandNotFiniteWarning` is
    warned at the first one (whatever ``warn`` says: it is a fault, not a limit).

    Record: ``count`` (3,) clipped samples per joint, ``calls`` samples, ``first_time`` / ``last_time`` [s] of a clip
    (None if none), ``first_allowed`` (3,) the allowed torque at the first clip, ``peak_command`` (3,) [N m],
    ``last_saturated`` (3,) bool, ``allowed`` (3,) the last sample's allowed torque. The warning
    (:class:`phantom_description.errors.SaturationWarning`, text :meth:`report`): with ``warn=True`` at the first clip,
    else when the owner calls :meth:`warn_once` (simulate: at the end of the run). ``where`` names the record in it.
    """

    def __init__(self, limit="peak", actuation: Actuation | None = None, warn: bool = True,
                 where: str = "Saturation.count") -> None:
        if isinstance(limit, str):
            limit = MotorLimit(limit, actuation)
        elif not callable(getattr(limit, "allowed", None)):
            raise ArgumentTypeError(f"limit must be 'peak', 'continuous' or an object with a method allowed(t, command) -> "
                            f"(3,) torques [N m], got {type(limit).__name__}")
        self.limit = limit
        self.limit_kind = str(getattr(limit, "name", type(limit).__name__))
        # a limit that says more of itself (note(): the thermal one's windings) is reported with its lowest allowed
        # torque, the one that changes over a run
        self._stateful = callable(getattr(limit, "note", None))
        self.warn = bool(warn)
        self.where = where
        self.reset()

    def reset(self) -> None:
        """Forget the recorded clips (not the motors' temperatures)."""
        self.count = np.zeros(3, dtype=int)
        self.calls = 0
        self.first_time: float | None = None
        self.last_time: float | None = None
        self.first_allowed: np.ndarray | None = None
        self.lowest_allowed: np.ndarray | None = None
        self.peak_command = np.zeros(3)
        self.last_saturated = np.zeros(3, dtype=bool)
        self.allowed: np.ndarray | None = None
        self._warned = False
        self.nonfinite = np.zeros(3, dtype=int)
        self.first_nonfinite_time: float | None = None
        self._t_last: float | None = None
        self._u_last = np.zeros(3)

    @property
    def saturated(self) -> bool:
        """Whether any sample was clipped since the last reset."""
        return bool(np.any(self.count))

    def apply(self, t: float, command: np.ndarray, stacklevel: int = 2) -> np.ndarray:
        """One sample: the limit asked once, ``command`` (3,) float [N m on theta] clipped and recorded; returns
        the applied torque. ``stacklevel`` as warnings.warn's, counted from here (2: the caller)."""
        c0, c1, c2 = command.tolist()
        if not math.isfinite(c0 + c1 + c2):  # NaN or inf somewhere (or a sum that overflows: looked at below)
            command = self._zero_nonfinite(t, command, stacklevel)
        allowed = self.allowed = np.asarray(self.limit.allowed(t, command), dtype=float)
        out, mask = saturate(command, allowed)
        self.calls += 1
        if self._stateful:  # its lowest allowed torque, for the report
            self.lowest_allowed = allowed.copy() if self.lowest_allowed is None else np.minimum(self.lowest_allowed,
                                                                                                 allowed)
        np.maximum(self.peak_command, np.abs(command), out=self.peak_command)
        self.last_saturated = mask
        if True in mask.tolist():  # (mask.any() costs ~1 us a sample: a reduction over three values)
            self.count += mask
            if self.first_time is None:
                self.first_time, self.first_allowed = float(t), allowed.copy()
            self.last_time = float(t)
            if self.warn and not self._warned:
                self.warn_once(stacklevel)
        return out

    def clip(self, command: np.ndarray) -> np.ndarray:
        """``command`` clipped to the last sample's allowed torque, not recorded (between samples); a NaN or inf
        entry gives zero torque."""
        out = saturate(command, self.allowed)[0]
        return out if np.isfinite(out).all() else np.where(np.isfinite(command), out, 0.0)

    def _zero_nonfinite(self, t: float, command: np.ndarray, stacklevel: int) -> np.ndarray:
        bad = ~np.isfinite(command)
        if not bad.any():  # three large finite values whose sum overflowed
            return command
        self.nonfinite += bad
        first = self.first_nonfinite_time is None
        if first:
            self.first_nonfinite_time = float(t)
            warnings.warn(f"non-finite torque command {command.tolist()} N m at t = {float(t):.6g} s: zero torque "
                          f"applied on joint(s) {[f'theta{i + 1}' for i in np.flatnonzero(bad)]} instead (recorded in "
                          f"{self.where.rsplit('.', 1)[0]}.nonfinite; later ones are counted, not warned)",
                          CommandNotFiniteWarning, stacklevel=stacklevel + 2)
        return np.where(bad, 0.0, command)

    def report(self) -> str:
        """The warning's text: the limit, the clipped samples per joint, the first clip and the peak command."""
        allowed = self.first_allowed if self.first_allowed is not None else self.allowed
        lim = "?" if allowed is None else _rounded(allowed)
        first = "none" if self.first_time is None else f"{self.first_time:.6g} s"
        if self._stateful and self.lowest_allowed is not None:
            what = (f"{self.limit_kind} limit, down to {_rounded(self.lowest_allowed)} N m on theta, "
                    f"{self.limit.note()}")
        else:
            what = f"{self.limit_kind} limit {lim} N m on theta"
        return (f"motor torque saturated ({what}): samples clipped per joint "
                f"{self.count.tolist()} of {self.calls}, first at t = {first}, peak command "
                f"{_rounded(self.peak_command)} N m (recorded in {self.where})")

    def warn_once(self, stacklevel: int = 2) -> None:
        """Warn (:class:`SaturationWarning`, :meth:`report`) unless this record warned already."""
        if not self._warned:
            self._warned = True
            warnings.warn(self.report(), SaturationWarning, stacklevel=stacklevel + 1)


class MotorSaturation(Controller, Saturation):
    """``controller`` with its torque clipped in motor space, every clip recorded (never silent): a
    :class:`Saturation` of the controller's command at every call (each call a sample).

    Each theta_i has its own motor: |tau_i| <= r_i x motor limit (``limit`` 'peak' = stall torque, or
    'continuous' = nominal torque; phantom_description.actuation), or, with ``limit="thermal"``, the thermal limit
    of :class:`phantom_pin.thermal.ThermalLimit`: the peak while the modelled windings are cool, cut back smoothly
    so that they never exceed their maximum (``thermal``: that limiter, default a new one on ``actuation``'s drives
    and the data file's motors at 25 degC ambient, starting at ambient; ``dt`` [s]: the sample period its bound is
    computed for; the heat is integrated over the time between calls with the previous call's torque held, so calls
    at the stages of an integrator heat it once per unit of time), or what any :class:`TorqueLimit` allows.
    ``winding_temperature`` [degC] (3,): the modelled windings (None for a limit without them).

    Records (:class:`Saturation`): ``count`` (3,) clipped calls per joint, ``calls``, ``first_time`` / ``last_time``
    [s] of a clip (None if none), ``peak_command`` (3,) [N m], ``last_saturated`` (3,) bool. ``warn=True`` warns
    (:class:`SaturationWarning`) on the first clip. :meth:`reset` clears the records, not the motors' temperatures
    (they do not cool because a loop restarts: ``thermal.reset()`` does that).
    """

    def __init__(self, controller: Controller, limit="peak", actuation: Actuation | None = None,
                 warn: bool = True, *, thermal: ThermalLimit | None = None, dt: float = 1e-3) -> None:
        if not callable(controller):
            raise TypeError(f"controller must be callable (t, theta, dtheta) -> tau, got {type(controller).__name__}")
        model = getattr(controller, "model", None)
        data = getattr(model, "device_data", None)  # a controller's own model (a PhantomModel), if it has one
        self.actuation = actuation or load_actuation(data)
        self.controller = controller
        self.thermal: ThermalLimit | None
        limit, self.thermal = resolve_limit(limit, thermal, data, self.actuation, dt)
        Saturation.__init__(self, limit, self.actuation, warn, where="MotorSaturation.count")

    @property
    def winding_temperature(self) -> np.ndarray | None:
        """Modelled winding temperatures [degC] (3,) (``limit="thermal"``), else None."""
        return None if self.thermal is None else self.thermal.winding_temperature

    def __call__(self, t, theta, dtheta):
        c = self.controller
        out = c(t, theta, dtheta)
        if type(out) is not np.ndarray or out.dtype != _F64 or out.shape != (3,):  # the message only when needed
            out = as_torque_command(out, f"the controller {controller_name(c)} at t = {float(t):.6g} s")
        return self.apply(t, out, stacklevel=3)

    def compiled_law(self, dt, sampled):
        """Compiled with its record (and its limit's state, the thermal one's) carried through the run and written back
        at the end; its warning, due at the first clip, is given at the end of the run with the text it had then."""
        why = _own_call(self, MotorSaturation)
        if why:
            return why
        c = self.controller
        law = (c.compiled_law(dt, sampled) if isinstance(c, Controller)
               else f"its controller {type(c).__name__} is a Python callable")
        if isinstance(law, str):
            return f"MotorSaturation's controller: {law}"
        to_limit = getattr(self.limit, "compiled_limit", None)
        if to_limit is None:
            return f"its limit {self.limit_kind!r} ({type(self.limit).__name__}) is a Python object"
        limit = to_limit(dt, sampled)
        if isinstance(limit, str):
            return f"MotorSaturation's limit: {limit}"
        record = {k: getattr(self, k) for k in ("count", "calls", "first_time", "last_time", "first_allowed",
                                                "lowest_allowed", "allowed", "peak_command", "last_saturated")}
        record["warned"] = self._warned
        return plant.saturation(law, limit, record, self.warn, self._from_compiled, owner=self)

    def _from_compiled(self, rec: dict) -> list:
        """The compiled run's final record written back; the warning it owes (its text as at the first clip)."""
        owed = []
        snap = rec["snapshot"]
        if snap is not None:  # report() as it read at the first clip: the record (and the windings) then
            self.count, self.calls, self.peak_command = snap["count"], snap["calls"], snap["peak_command"]
            self.lowest_allowed, self.first_time = snap["lowest_allowed"], snap["first_time"]
            self.first_allowed = snap["first_allowed"]
            thermal = self.thermal
            if thermal is not None:
                now = thermal.network._tw, getattr(thermal, "hottest", None)
                thermal.network._tw, thermal.hottest = snap["winding"].tolist(), snap["hottest"]
            owed.append((self.report(), SaturationWarning))
            if thermal is not None:
                thermal.network._tw, thermal.hottest = now
        self.count, self.calls = rec["count"], rec["calls"]
        self.first_time, self.last_time = rec["first_time"], rec["last_time"]
        self.first_allowed, self.lowest_allowed = rec["first_allowed"], rec["lowest_allowed"]
        self.allowed = self.limit.torque if isinstance(self.limit, MotorLimit) else rec["allowed"]
        self.peak_command, self.last_saturated, self._warned = rec["peak_command"], rec["last_saturated"], rec["warned"]
        return owed


class ComputationDelay(Controller):
    """``controller`` with its command delayed by ``samples`` whole periods ``dt``: computation delay.

    For a sampled loop (``simulate(..., zero_order_hold=True)`` or a user's own 1 kHz loop): call it once per
    sample, in order, at t_k = k dt. The command computed at sample k (from what the controller saw at t_k) is
    returned at sample k + ``samples``, so under the zero-order hold it acts over [t_{k+samples}, t_{k+samples+1}).
    Over the first ``samples`` samples it returns ``initial`` [N m] (3,), by default the first command computed (the
    arm held as it was at t_0). t = 0 restarts it. A call off the sample grid or out of order raises ValueError
    (a continuous-time law, ``zero_order_hold=False``, would call it at RK4's stages).
    """

    def __init__(self, controller: Controller, samples: int, dt: float, initial=None) -> None:
        if not callable(controller):
            raise TypeError(f"controller must be callable (t, theta, dtheta) -> tau, got {type(controller).__name__}")
        if isinstance(samples, (bool, np.bool_)) or not isinstance(samples, (int, np.integer)) or samples < 0:
            raise ValueError(f"samples must be a whole number of samples >= 0, got {samples!r}")
        self.controller = controller
        self.model = getattr(controller, "model", None)
        self.samples = int(samples)
        self.dt = as_positive_float(dt, "dt", "s")
        self.initial = None if initial is None else as_vec3(initial, "initial", "single").copy()
        self._buffer: list[np.ndarray] = []
        self._next = 0

    def __call__(self, t, theta, dtheta):
        x = float(t) / self.dt
        k = int(round(x))
        if abs(x - k) > 1e-6 or k < 0:
            raise ValueError(f"ComputationDelay is sampled at t = k dt (dt = {self.dt:g} s), got t = {t!r}: use "
                             f"zero_order_hold=True")
        if k == 0:
            self._buffer, self._next = [], 0
        if k != self._next:
            raise ValueError(f"ComputationDelay called at sample {k}, expected sample {self._next} (once per sample, "
                             f"in order)")
        self._next = k + 1
        u = np.asarray(self.controller(t, theta, dtheta), dtype=float)
        self._buffer.append(u)
        if k >= self.samples:
            out = self._buffer[k - self.samples]
            self._buffer[k - self.samples] = None  # keep only the commands still to come
            return out
        return self._buffer[0] if self.initial is None else self.initial

    def compiled_law(self, dt, sampled):
        """Compiled when the run calls it at its own samples only: ``zero_order_hold=True`` and the run's dt."""
        why = _own_call(self, ComputationDelay)
        if why:
            return why
        if not sampled:
            return "ComputationDelay is called at the samples only (zero_order_hold=True); the Python path refuses it"
        if float(dt) != self.dt:
            return f"ComputationDelay's dt = {self.dt:g} s is not the run's dt = {dt:g} s"
        c = self.controller
        law = (c.compiled_law(dt, sampled) if isinstance(c, Controller)
               else f"its controller {type(c).__name__} is a Python callable")
        if isinstance(law, str):
            return f"ComputationDelay's controller: {law}"
        return plant.delay(law, self.samples, self.initial, self._from_compiled, owner=self)

    def _from_compiled(self, next_sample: int, buffer: list) -> None:
        self._next, self._buffer = next_sample, buffer

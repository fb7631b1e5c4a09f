"""Joint friction of the Premium 1.5: Coulomb plus viscous, eq. (11)-(14), with Table 2's values.

Friction acts on the paper's motor angles theta (theta3 absolute; docs/conventions.md). Following
eq. (15), tau = Y pi, the friction torque ``tau_f`` of eq. (11) is what the motors must ADD to the
rigid-body torque, so the power friction dissipates is ``dtheta . tau_f`` and per joint

    dtheta_i tau_f_i = pi_fc_i |dtheta_i| + pi_fv_i dtheta_i^2 >= 0   iff   |dtheta_i| <= pi_fc_i / |pi_fv_i|

when pi_fv_i < 0. Table 2's viscous values are negative (pi16..pi18 = -57e-4, -35e-4, -5e-4 N m s/rad),
so the identified model is dissipative only below those speeds (12.4, 7.2, 49.6 rad/s); outside it the
checked functions warn with :class:`FrictionWarning`. The identified values are kept as identified.
The smooth variant replaces sgn(dtheta) by tanh(dtheta / velocity_scale) for simulation.
Numbers, tool-tip speeds and why the URDF carries no friction: docs/friction.md.

Stick-slip for the plant (:class:`Stiction`): Coulomb friction with a breakaway level, solved implicitly.
eq. (11) with sgn or tanh cannot hold a joint at rest under a torque below its Coulomb level (docs/friction.md).
:class:`Stiction` can: per theta joint, friction opposes the motion with pi_fc (sliding) and holds the joint at
rest against any torque up to ``static`` (breakaway, >= pi_fc); the viscous term pi_fv dtheta is explicit.
It is applied by ``phantom_pin.simulation.simulate(..., friction=Stiction(...), method="semi_implicit_euler")``
or ``method="moreau_midpoint"`` as a velocity-level impulse (Moreau time stepping, :meth:`Stiction.impulse`). The data file gives no breakaway
torque: ``static`` is an assumption of whoever builds the plant.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from phantom_description.base_parameters import friction_parameters
from phantom_description.checks import MAX_SPEED, as_nonnegative_float, as_per_joint, as_positive_int, as_vec3
from phantom_description.device_data import DeviceData, load_device_data
from phantom_description.errors import ArgumentError, ArgumentTypeError

from .errors import FrictionWarning

__all__ = [
    "FRICTION_OPTIONS",
    "FrictionWarning",
    "friction_mode",
    "friction_torque",
    "DEFAULT_VELOCITY_SCALE",
    "JointFriction",
    "coulomb_viscous",
    "smooth_coulomb_viscous",
    "load_friction",
    "Stiction",
]

#: Velocity scale [rad/s] of the smooth Coulomb term tanh(dtheta / scale) (docs/friction.md): it
#: reaches 96 % of the Coulomb value at 2 x scale = 0.1 rad/s (about 2 cm/s at the tool tip). Its slope
#: at rest pi_fc / scale makes a stiff mode: the fastest eigenvalue of M^-1 diag(pi_fc / scale) is below
#: 1080 1/s at any angle (time constant > 0.9 ms), so RK4 (stable to |lambda dt| <= 2.78) is stable up to
#: dt = 2.5 ms; dt = 1 ms has a margin of 2.5 (tests/test_friction.py measures it).
DEFAULT_VELOCITY_SCALE = 0.05


#: The values of every ``friction=`` argument of the package (model, fast model, batch, simulation):
#: ``False`` none, ``True`` eq. (11) with sgn, ``"smooth"`` tanh (docs/friction.md). Nothing else is
#: accepted, not even ``None`` (it is an error, on the checked and on the fast face alike).
FRICTION_OPTIONS = (False, True, "smooth")


def friction_mode(friction) -> int:
    """The ``friction=`` option as 0 (``False``), 1 (``True``, eq. 11 with sgn) or 2 (``"smooth"``, tanh).

    The one parser of the option. Raises :class:`ValueError` (``TypeError`` for a non-option type) for
    any other value, ``None`` included. Identity tests first: a few tens of nanoseconds per call.
    """
    if friction is False:
        return 0
    if friction is True:
        return 1
    if isinstance(friction, str):
        if friction == "smooth":
            return 2
        raise ValueError(f"friction must be False, True or 'smooth', got {friction!r}")
    if isinstance(friction, np.bool_):
        return int(bool(friction))
    raise ArgumentTypeError(f"friction must be False, True or 'smooth', got {type(friction).__name__} {friction!r}")


def _as_smooth(smooth) -> bool:
    """``smooth`` (a bool) checked: ``True`` tanh variant, ``False`` eq. (11) with sgn; anything else raises."""
    if smooth is True or smooth is False:
        return smooth
    if isinstance(smooth, np.bool_):
        return bool(smooth)
    raise ArgumentTypeError(f"smooth must be True or False, got {type(smooth).__name__} {smooth!r}")


def coulomb_viscous(dtheta, coulomb, viscous) -> np.ndarray:
    """Eq. (11)/(12): tau_f = pi_fc sgn(dtheta) + pi_fv dtheta, elementwise, shape of ``dtheta``.

    sgn is numpy's sign (sgn(0) = 0), as in phantom_pin.closed_form.regressor_friction (eq. 13).
    No checking (the fast path); see :meth:`JointFriction.torque` for the checked one.
    """
    return friction_torque(dtheta, coulomb, viscous, 1.0, 1)


def smooth_coulomb_viscous(dtheta, coulomb, viscous, velocity_scale) -> np.ndarray:
    """Smooth eq. (11): tau_f = pi_fc tanh(dtheta / velocity_scale) + pi_fv dtheta (for simulation)."""
    return friction_torque(dtheta, coulomb, viscous, velocity_scale, 2)


def friction_torque(dtheta, coulomb, viscous, velocity_scale, mode: int, deadband: float = 0.0):
    """The friction law, eq. (11)-(12): tau_f = pi_fc s(dtheta) + pi_fv dtheta, elementwise; no checking.

    ``mode`` as :func:`friction_mode` gives it: 1 (``True``) s = sgn(dtheta) (numpy's sign, sgn(0) = 0; with
    ``deadband`` > 0 [rad/s], s = 0 for |dtheta| <= deadband), 2 (``"smooth"``) s = tanh(dtheta /
    ``velocity_scale``); 0 (``False``) returns None (no friction). ``coulomb`` pi_fc [N m], ``viscous`` pi_fv
    [N m s/rad], per joint (phantom_description.base_parameters.friction_parameters slices them out of pi or
    beta). The one implementation of the law: both faces of the model, :class:`JointFriction`, the closed form,
    the numpy kernels and phantom_pin.control.FrictionCompensation call it; the compiled kernels' copy
    (phantom_pin.fast._numba._friction) is held to it to 1e-15 by tests/test_kernels.py.
    """
    if mode == 1:
        if deadband:
            return coulomb * np.where(np.abs(dtheta) > deadband, np.sign(dtheta), 0.0) + viscous * dtheta
        return coulomb * np.sign(dtheta) + viscous * dtheta
    if mode == 2:
        return coulomb * np.tanh(dtheta / velocity_scale) + viscous * dtheta
    return None


def _dissipative_speed(coulomb: np.ndarray, viscous: np.ndarray) -> np.ndarray:
    out = np.full(3, np.inf)
    neg = viscous < 0.0
    out[neg] = coulomb[neg] / -viscous[neg]
    return out


def _smooth_dissipative_speed(coulomb: np.ndarray, viscous: np.ndarray, scale: float) -> np.ndarray:
    """Root w > 0 of pi_fc tanh(w / s) = |pi_fv| w per joint (bisection; inf if pi_fv >= 0)."""
    out = np.full(3, np.inf)
    for i in range(3):
        a, b = coulomb[i], -viscous[i]
        if b <= 0.0:
            continue
        if a / scale <= b:  # slope at 0 already below |pi_fv| w: never dissipative away from 0
            out[i] = 0.0
            continue
        lo, hi = 0.0, a / b  # f(w) = a tanh(w/s) - b w: > 0 just above 0, <= 0 at a / b
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if a * np.tanh(mid / scale) - b * mid > 0.0:
                lo = mid
            else:
                hi = mid
        out[i] = lo
    return out


@dataclass(frozen=True)
class JointFriction:
    """Coulomb + viscous friction on theta1..theta3, eq. (11)-(14).

    ``coulomb`` = (pi13, pi14, pi15) [N m], ``viscous`` = (pi16, pi17, pi18) [N m s/rad] (eq. 14),
    ``velocity_scale`` [rad/s] of the smooth variant. Build with :func:`load_friction` (Table 2).
    """

    coulomb: np.ndarray
    viscous: np.ndarray
    velocity_scale: float = DEFAULT_VELOCITY_SCALE
    dissipative_speed: np.ndarray = field(init=False, repr=False)
    smooth_dissipative_speed: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        c = np.array(self.coulomb, dtype=float)
        v = np.array(self.viscous, dtype=float)
        if isinstance(self.velocity_scale, (bool, np.bool_)) or not isinstance(
                self.velocity_scale, (int, float, np.integer, np.floating)):
            raise ArgumentTypeError(f"velocity_scale must be a positive finite speed [rad/s], got "
                            f"{type(self.velocity_scale).__name__} {self.velocity_scale!r}")
        s = float(self.velocity_scale)
        if c.shape != (3,) or v.shape != (3,) or not (np.all(np.isfinite(c)) and np.all(np.isfinite(v))):
            raise ValueError(f"coulomb and viscous must be finite vectors of 3, got {c!r}, {v!r}")
        if np.any(c < 0.0):
            raise ValueError(f"Coulomb friction pi13..pi15 must be >= 0 N m, got {c}")
        if not (np.isfinite(s) and s > 0.0):
            raise ValueError(f"velocity_scale must be a positive finite speed [rad/s], got {self.velocity_scale!r}")
        for a in (c, v):
            a.setflags(write=False)
        ds, dss = _dissipative_speed(c, v), _smooth_dissipative_speed(c, v, s)
        for a in (ds, dss):
            a.setflags(write=False)
        object.__setattr__(self, "coulomb", c)
        object.__setattr__(self, "viscous", v)
        object.__setattr__(self, "velocity_scale", s)
        # |dtheta_i| at which eq. (11) stops dissipating: pi_fc_i / |pi_fv_i| (inf if pi_fv_i >= 0).
        object.__setattr__(self, "dissipative_speed", ds)
        # The same for the smooth variant (slightly below: tanh < 1).
        object.__setattr__(self, "smooth_dissipative_speed", dss)

    @property
    def pi(self) -> np.ndarray:
        """pi_f = (pi_fc1..3, pi_fv1..3), eq. (14) (Table 2's pi13..pi18)."""
        return np.concatenate([self.coulomb, self.viscous])

    # -- fast path: no checks, no warnings -----------------------------------------------------------------------
    def torque_unchecked(self, dtheta, smooth: bool = False) -> np.ndarray:
        """Eq. (11) (or its smooth variant) without any checking; for 1 kHz loops."""
        return friction_torque(dtheta, self.coulomb, self.viscous, self.velocity_scale, 2 if smooth else 1)

    # -- checked ---------------------------------------------------------------------------------------------------
    def is_dissipative(self, dtheta, smooth: bool = False) -> np.ndarray:
        """Per joint, whether ``dtheta_i tau_f_i >= 0`` holds at this speed, shape of ``dtheta`` (bool)."""
        dtheta = as_vec3(dtheta, "dtheta")
        smooth = _as_smooth(smooth)
        limit = self.smooth_dissipative_speed if smooth else self.dissipative_speed
        return np.abs(dtheta) <= limit

    def check_speed(self, dtheta, smooth: bool = False, stacklevel: int = 2) -> None:
        """Warn (:class:`FrictionWarning`) if a speed is outside the dissipative range."""
        ok = self.is_dissipative(dtheta, smooth)
        if not np.all(ok):
            limit = self.smooth_dissipative_speed if smooth else self.dissipative_speed
            joints = sorted({int(j) + 1 for j in np.nonzero(~ok)[-1]})
            peak = np.max(np.abs(np.asarray(dtheta, dtype=float)).reshape(-1, 3), axis=0)
            warnings.warn(
                f"joint speed outside the range where the identified friction (eq. 11, Table 2's negative "
                f"viscous pi16..pi18) is dissipative: joints {joints}, max |dtheta| = {peak.round(3).tolist()} "
                f"rad/s, dissipative up to {limit.round(3).tolist()} rad/s (docs/friction.md)",
                FrictionWarning, stacklevel=stacklevel + 1)

    def torque(self, dtheta, smooth: bool = False) -> np.ndarray:
        """Friction torque tau_f of eq. (11)-(12), shape (..., 3), added to the motor torque (eq. 15).

        ``smooth=True`` uses tanh(dtheta / velocity_scale) for sgn(dtheta). ``dtheta`` must be finite with
        last axis 3; a speed outside the dissipative range warns with :class:`FrictionWarning`.
        """
        dtheta = as_vec3(dtheta, "dtheta")
        smooth = _as_smooth(smooth)
        self.check_speed(dtheta, smooth, stacklevel=2)
        return self.torque_unchecked(dtheta, smooth)

    def power(self, dtheta, smooth: bool = False) -> np.ndarray:
        """Power dissipated by friction, dtheta . tau_f [W], shape (...,); >= 0 inside the range."""
        dtheta = as_vec3(dtheta, "dtheta")
        smooth = _as_smooth(smooth)
        return np.sum(dtheta * self.torque_unchecked(dtheta, smooth), axis=-1)


def load_friction(data: DeviceData | None = None, velocity_scale: float = DEFAULT_VELOCITY_SCALE) -> JointFriction:
    """Table 2's friction, pi13..pi18 of the data file (eq. 14), as a :class:`JointFriction`."""
    coulomb, viscous = friction_parameters((data or load_device_data()).pi_table2)
    return JointFriction(coulomb=coulomb, viscous=viscous, velocity_scale=velocity_scale)


#: Most projected Gauss-Seidel sweeps per step a :class:`Stiction` takes (its default 30 converges the 3 x 3
#: problem to rounding: tests/test_plant.py).
STICTION_MAX_ITERATIONS = 10_000


@dataclass(frozen=True)
class Stiction:
    """Stick-slip friction on theta1..3: ``coulomb`` (sliding) and ``static`` (breakaway) [N m], ``viscous``
    [N m s/rad], ``stick_speed`` [rad/s] below which a joint counts as at rest. Build with :meth:`from_friction`."""

    coulomb: np.ndarray
    static: np.ndarray
    viscous: np.ndarray
    stick_speed: float = 1e-6
    iterations: int = 30

    def __post_init__(self) -> None:
        c, s = as_per_joint(self.coulomb, "coulomb", "N m"), as_per_joint(self.static, "static", "N m")
        v = as_per_joint(self.viscous, "viscous", "N m s/rad")
        if np.any(c < 0.0) or np.any(s < c):
            raise ArgumentError(f"need 0 <= coulomb <= static per joint [N m], got coulomb {c.tolist()}, "
                                f"static {s.tolist()}")
        as_nonnegative_float(self.stick_speed, "stick_speed", maximum=MAX_SPEED, unit="rad/s")
        as_positive_int(self.iterations, "iterations", maximum=STICTION_MAX_ITERATIONS,
                        what=" (projected Gauss-Seidel sweeps per step)")
        object.__setattr__(self, "coulomb", c)
        object.__setattr__(self, "static", s)
        object.__setattr__(self, "viscous", v)

    @classmethod
    def from_friction(cls, friction: JointFriction, static_ratio: float = 1.0, viscous: bool = True,
                      stick_speed: float = 1e-6) -> "Stiction":
        """Table 2's friction (``model.friction_model``) with breakaway = ``static_ratio`` x Coulomb (>= 1)."""
        if not (math.isfinite(static_ratio) and static_ratio >= 1.0):
            raise ArgumentError(f"static_ratio must be >= 1 (breakaway at least the sliding friction), "
                                f"got {static_ratio!r}")
        return cls(coulomb=friction.coulomb, static=static_ratio * friction.coulomb,
                   viscous=friction.viscous if viscous else np.zeros(3), stick_speed=stick_speed)

    def impulse(self, W: np.ndarray, v_free: np.ndarray, v_prev: np.ndarray, h: float) -> np.ndarray:
        """The step's friction impulse lambda (3,) [N m s]; v = v_free + W lambda.

        Moreau time stepping: with W = M^-1 and the velocity the step would reach without dry friction,
        v_free, the step's generalised friction impulse lambda solves, per joint,

            v_i = v_free,i + (W lambda)_i,  |lambda_i| <= mu_i h,  lambda_i v_i <= 0,  v_i != 0 => |lambda_i| = mu_i h

        (mu_i = ``static``_i when joint i was at rest, |dtheta_i| <= ``stick_speed``, else pi_fc,i), by projected
        Gauss-Seidel on the 3 x 3 problem. It only ever removes energy: lambda . v <= 0 (tests/test_plant.py).
        """
        mu = np.where(np.abs(v_prev) <= self.stick_speed, self.static, self.coulomb) * h
        v = v_free.copy()
        Wd = np.diag(W).tolist()
        lo, hi = (-mu).tolist(), mu.tolist()
        lm = [0.0, 0.0, 0.0]
        for _ in range(self.iterations):
            change = 0.0
            for i in range(3):
                new = min(max(lm[i] - float(v[i]) / Wd[i], lo[i]), hi[i])
                d = new - lm[i]
                if d != 0.0:
                    v += W[:, i] * d
                    lm[i] = new
                    change = max(change, abs(d) * Wd[i])
            if change <= 1e-15 * (1.0 + float(np.max(np.abs(v)))):  # converged (velocity change below round-off)
                break
        return np.array(lm)

"""The friction models the identification fits, and the same laws as plant friction for the synthetic device.

Per theta joint i, with v = dtheta_i and the motor angle phi_i = r_i theta_i (r_i the transmission ratio of the
data file, phantom_description.actuation):

- ``"coulomb-viscous"``, eq. (11): tau_f = F_c sgn(v) + F_v v (Table 2's pi13..pi18);
- ``"stribeck"`` (Armstrong-Helouvry, Dupont & Canudas de Wit 1994, the static Stribeck curve):

      tau_f = [F_c + (F_s - F_c) exp(-|v / v_s|^delta)] sgn(v) + F_v v

  with the breakaway torque F_s (the friction at the onset of motion), the Stribeck velocity v_s [rad/s] and the
  shape exponent delta (2: Gaussian, 1: Tustin's exponential); F_c = F_s gives eq. (11) back;
- ``"stribeck-ripple"``: the Stribeck curve plus a torque periodic in the motor angle (capstan eccentricity,
  cable and brush effects repeat with every motor revolution),

      tau_r = sum_{k=1..H} a_ik cos(k phi_i) + b_ik sin(k phi_i),   phi_i = r_i theta_i,

  with H harmonics (``RIPPLE_HARMONICS``); phi_i is counted from theta_i = 0.

The torque is what the motors must add (the sign of eq. 15). In the fit the terms linear in the parameters (F_c,
F_v, F_s - F_c, a, b) join the 14 base columns (:func:`extra_columns`); v_s and delta enter nonlinearly and are
refined after the linear fit (phantom_pin.identification.estimation). :class:`DeviceFriction` is the same law
with sgn replaced by tanh(v / velocity_scale) (as phantom_pin.friction's smooth friction), a friction law of the
true state for ``phantom_pin.simulation.simulate(..., friction=DeviceFriction(...))``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from phantom_description.checks import as_per_joint

from ..friction import DEFAULT_VELOCITY_SCALE, friction_torque

__all__ = ["FRICTION_MODELS", "DEFAULT_FRICTION_MODEL", "RIPPLE_HARMONICS", "VELOCITY_BOUNDS", "SHAPE_BOUNDS",
           "check_friction_model", "stribeck_curve", "stribeck_friction", "ripple_torque", "extra_columns",
           "extra_names", "n_extra", "DeviceFriction"]

FRICTION_MODELS = ("coulomb-viscous", "stribeck", "stribeck-ripple")
DEFAULT_FRICTION_MODEL = "coulomb-viscous"
#: Harmonics of the motor angle in the ripple term (per joint: 2 x RIPPLE_HARMONICS coefficients).
RIPPLE_HARMONICS = 3
#: Range of the Stribeck velocity v_s [rad/s] searched by the nonlinear refinement: from below the speeds the fit
#: sees (the equations below ``min_speed`` are dropped) to well above the friction's low-speed range.
VELOCITY_BOUNDS = (0.05, 3.0)
#: Range of the shape exponent delta (Armstrong-Helouvry et al. 1994 report 0.5 to 2 for real machines).
SHAPE_BOUNDS = (0.5, 4.0)


def check_friction_model(friction_model) -> str:
    """``friction_model`` checked: one of :data:`FRICTION_MODELS` (ValueError naming it otherwise)."""
    if not isinstance(friction_model, str) or friction_model not in FRICTION_MODELS:
        raise ValueError(f"friction_model must be one of {FRICTION_MODELS}, got {friction_model!r}")
    return friction_model


def n_extra(friction_model: str, harmonics: int = RIPPLE_HARMONICS) -> int:
    """Number of linear friction parameters beyond the 14 base parameters: 0, 3 (F_s - F_c) or 3 + 6 H."""
    return {"coulomb-viscous": 0, "stribeck": 3, "stribeck-ripple": 3 + 6 * harmonics}[friction_model]


def extra_names(friction_model: str, harmonics: int = RIPPLE_HARMONICS) -> tuple[str, ...]:
    """Names of the extra linear parameters in the order of :func:`extra_columns`."""
    names = []
    if friction_model != "coulomb-viscous":
        names += [f"stribeck_excess{i}" for i in (1, 2, 3)]
    if friction_model == "stribeck-ripple":
        for i in (1, 2, 3):
            for k in range(1, harmonics + 1):
                names += [f"ripple_cos{i}_{k}", f"ripple_sin{i}_{k}"]
    return tuple(names)


def stribeck_curve(dtheta, velocity, shape) -> np.ndarray:
    """exp(-|dtheta / v_s|^delta) per joint, shape of ``dtheta`` (..., 3): 1 at rest, 0 far above v_s."""
    return np.exp(-np.abs(np.asarray(dtheta, dtype=float) / velocity) ** shape)


def stribeck_friction(dtheta, coulomb, breakaway, velocity, shape, viscous, velocity_scale: float | None = None):
    """The Stribeck friction torque (..., 3) [N m] (module docstring); sgn(v), or tanh(v / ``velocity_scale``).

    Built on phantom_pin.friction.friction_torque (eq. 11) with the speed-dependent Coulomb level
    F_c + (F_s - F_c) exp(-|v / v_s|^delta). No checking (a plant's inner loop calls it).
    """
    level = coulomb + (breakaway - coulomb) * stribeck_curve(dtheta, velocity, shape)
    if velocity_scale is None:
        return friction_torque(dtheta, level, viscous, 1.0, 1)
    return friction_torque(dtheta, level, viscous, velocity_scale, 2)


def ripple_torque(theta, ratio, cos, sin) -> np.ndarray:
    """sum_k a_ik cos(k r_i theta_i) + b_ik sin(k r_i theta_i), shape of ``theta`` (..., 3) [N m].

    ``cos``, ``sin`` (3, H) [N m]; ``ratio`` (3,) the transmission ratios (motor angle = ratio x theta).
    """
    cos, sin = np.asarray(cos, dtype=float), np.asarray(sin, dtype=float)
    k = np.arange(1, cos.shape[1] + 1)
    phi = np.asarray(theta, dtype=float)[..., :, None] * (np.asarray(ratio, dtype=float)[:, None] * k)  # (..., 3, H)
    return np.sum(cos * np.cos(phi) + sin * np.sin(phi), axis=-1)


def extra_columns(friction_model: str, theta, dtheta, velocity=None, shape=None, ratio=None,
                  harmonics: int = RIPPLE_HARMONICS) -> np.ndarray:
    """The regressor columns (..., 3, n_extra) of the extra linear friction parameters (:func:`extra_names`).

    Joint i's columns act on joint i's equation only: sgn(v_i) exp(-|v_i / v_s,i|^delta_i) for F_s,i - F_c,i,
    then cos(k phi_i), sin(k phi_i) for the ripple. ``velocity``, ``shape`` (3,) for the Stribeck models,
    ``ratio`` (3,) for the ripple.
    """
    theta, dtheta = np.asarray(theta, dtype=float), np.asarray(dtheta, dtype=float)
    out = np.zeros(dtheta.shape + (n_extra(friction_model, harmonics),))
    if friction_model == "coulomb-viscous":
        return out
    s = np.sign(dtheta) * stribeck_curve(dtheta, velocity, shape)
    for i in range(3):
        out[..., i, i] = s[..., i]
    if friction_model == "stribeck-ripple":
        k = np.arange(1, harmonics + 1)
        for i in range(3):
            phi = theta[..., i, None] * (float(ratio[i]) * k)  # (..., H)
            base = 3 + 2 * harmonics * i
            out[..., i, base:base + 2 * harmonics:2] = np.cos(phi)
            out[..., i, base + 1:base + 2 * harmonics:2] = np.sin(phi)
    return out


@dataclass(frozen=True)
class DeviceFriction:
    """A plant's friction law: Stribeck with a smooth sign plus ripple in the motor angle (module docstring).

    ``coulomb`` F_c, ``breakaway`` F_s (default F_c: no Stribeck effect) [N m], ``viscous`` F_v [N m s/rad],
    ``stribeck_velocity`` v_s [rad/s], ``stribeck_shape`` delta, per joint (scalars or (3,)); ``ripple_cos``,
    ``ripple_sin`` (3, H) [N m] and ``ratio`` (3,) for the ripple; ``velocity_scale`` [rad/s] of tanh (that of
    phantom_pin.friction's smooth friction). Call it as ``law(theta, dtheta) -> tau_f`` (3,) or (..., 3).
    """

    coulomb: np.ndarray
    viscous: np.ndarray
    breakaway: np.ndarray | None = None
    stribeck_velocity: np.ndarray | float = 0.3
    stribeck_shape: np.ndarray | float = 2.0
    ripple_cos: np.ndarray | None = None
    ripple_sin: np.ndarray | None = None
    ratio: np.ndarray | None = None
    velocity_scale: float = DEFAULT_VELOCITY_SCALE

    def __post_init__(self) -> None:
        c = as_per_joint(self.coulomb, "coulomb", "N m", nonnegative=True)
        v = as_per_joint(self.viscous, "viscous", "N m s/rad")
        s = c if self.breakaway is None else as_per_joint(self.breakaway, "breakaway", "N m", nonnegative=True)
        vs = as_per_joint(self.stribeck_velocity, "stribeck_velocity", "rad/s", nonnegative=True)
        d = as_per_joint(self.stribeck_shape, "stribeck_shape", nonnegative=True)
        if np.any(vs <= 0) or np.any(d <= 0):
            raise ValueError(f"stribeck_velocity and stribeck_shape must be positive, got {vs.tolist()}, {d.tolist()}")
        if (self.ripple_cos is None) != (self.ripple_sin is None):
            raise ValueError("ripple_cos and ripple_sin go together (both (3, H) or both None)")
        rc = np.zeros((3, 0)) if self.ripple_cos is None else np.array(self.ripple_cos, dtype=float)
        rs = np.zeros((3, 0)) if self.ripple_sin is None else np.array(self.ripple_sin, dtype=float)
        if rc.ndim != 2 or rc.shape[0] != 3 or rc.shape != rs.shape or not np.all(np.isfinite(rc) & np.isfinite(rs)):
            raise ValueError(f"ripple_cos and ripple_sin must be finite (3, H) arrays, got {rc.shape}, {rs.shape}")
        if rc.shape[1] and self.ratio is None:
            raise ValueError("a ripple needs the transmission ratios (ratio, (3,)): the motor angle is ratio x theta")
        r = np.ones(3) if self.ratio is None else as_per_joint(self.ratio, "ratio")
        if not float(self.velocity_scale) > 0:
            raise ValueError(f"velocity_scale must be a positive speed [rad/s], got {self.velocity_scale!r}")
        for name, a in (("coulomb", c), ("viscous", v), ("breakaway", s), ("stribeck_velocity", vs),
                        ("stribeck_shape", d), ("ripple_cos", rc), ("ripple_sin", rs), ("ratio", r)):
            a = np.array(a)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        object.__setattr__(self, "velocity_scale", float(self.velocity_scale))

    def __call__(self, theta, dtheta) -> np.ndarray:
        """tau_f (..., 3) [N m] at the true state, smooth in dtheta; no checking (the plant's stages call it)."""
        tau = stribeck_friction(dtheta, self.coulomb, self.breakaway, self.stribeck_velocity, self.stribeck_shape,
                                self.viscous, self.velocity_scale)
        if self.ripple_cos.shape[1]:
            tau = tau + ripple_torque(theta, self.ratio, self.ripple_cos, self.ripple_sin)
        return tau

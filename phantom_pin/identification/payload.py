"""The set-up around the arm: how it is mounted, and a known payload at the tool (gimbal, counterweight, sensor).

**Mounting** (``MOUNTINGS``): ``"upright"`` (the paper's: {s} with y up, gravity (0, -g, 0) in {s}) or
``"upside-down"`` (the base hangs from above, rotated by pi about a horizontal axis: gravity (0, +g, 0) in {s}).
Upside down, the gravity torque N(theta) of eq. (7) changes sign, and nothing else does: M and C do not depend
on gravity. So the same 14 base parameters describe both mountings, pi11 and pi12 entering the torques with the
opposite sign (:func:`gravity_sign`); identify returns them as the device's upright values. A tilted mounting
makes gravity act along the turret's axis too and changes the identifiable set (not handled here).

**Payload** (:class:`Payload`): a rigid body fixed to the tool frame {t} (eq. 3-4): its mass m [kg], its centre
of mass c [m] in {t}, and its inertia I_c [kg m^2] about c in the axes of {t} (default 0: a point mass). Its
generalised force on theta, by the virtual work of Newton's and Euler's equations at c,

    tau_p = J_c^T m (a_c - g_s) + J_w^T (I ddw + w x I w),   J_c = J_v - [P]x J_w,   P = p + R c,

with J^s = (J_v; J_w) the spatial Jacobian of eq. (5) (V^s = (p_dot - w x p; w), so a point P of the body moves
at J_c theta_dot), a_c = J_c ddtheta + (d J_c / dt) theta_dot, ddw = J_w ddtheta + (d J_w / dt) theta_dot and
I = R I_c R^T. The time derivatives of the Jacobians along the motion are central differences along theta_dot
(step ``DERIVATIVE_STEP`` rad: truncation and rounding both below 1e-9 relative). tests/test_identification.py
checks tau_p against Pinocchio with the payload as the inertial of the URDF's tool_frame. A payload whose centre
of mass lies off the forearm's axis is outside the model's structure (eq. 7-10 hold no such terms), so the
identification does not fit it: it subtracts its known torque (``identify(..., payload=...)``) and returns the
bare arm's parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from phantom_description.checks import as_nonnegative_float, as_vec3

from .. import closed_form as cf

__all__ = ["MOUNTINGS", "Payload", "check_mounting", "gravity_sign", "gravity_vector", "DERIVATIVE_STEP"]

MOUNTINGS = ("upright", "upside-down")
#: Step [rad] of the central differences of the Jacobians along theta_dot (per unit of |theta_dot| dt).
DERIVATIVE_STEP = 1e-5


def check_mounting(mounting) -> str:
    """``mounting`` checked: one of :data:`MOUNTINGS` (ValueError naming it otherwise)."""
    if not isinstance(mounting, str) or mounting not in MOUNTINGS:
        raise ValueError(f"mounting must be one of {MOUNTINGS}, got {mounting!r}")
    return mounting


def gravity_sign(mounting: str) -> float:
    """+1 upright, -1 upside down: the factor of N(theta), i.e. of pi11 and pi12 in the torques."""
    return 1.0 if check_mounting(mounting) == "upright" else -1.0


def gravity_vector(mounting: str, g: float) -> np.ndarray:
    """Gravity's acceleration in {s} [m/s^2]: (0, -g, 0) upright, (0, +g, 0) upside down ({s} has y up)."""
    return np.array([0.0, -gravity_sign(mounting) * float(g), 0.0])


def _skew(v: np.ndarray) -> np.ndarray:
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


@dataclass(frozen=True)
class Payload:
    """A rigid body fixed to the tool frame {t}: ``mass`` [kg], ``com`` (3,) [m] in {t}, ``inertia`` (3, 3)
    [kg m^2] about the centre of mass in {t}'s axes (symmetric, positive semi-definite; default 0). Module
    docstring for its torque; ``name`` labels it in files (e.g. "gimbal", "force sensor")."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray | None = None
    name: str = "payload"

    def __post_init__(self) -> None:
        m = as_nonnegative_float(self.mass, "payload mass", unit="kg")
        c = as_vec3(self.com, "payload com", "single", bound=1.0, unit="m").copy()
        I = np.zeros((3, 3)) if self.inertia is None else np.array(self.inertia, dtype=float)
        if I.shape != (3, 3) or not np.all(np.isfinite(I)):
            raise ValueError(f"payload inertia must be a finite (3, 3) matrix [kg m^2], got shape {I.shape}")
        if not np.allclose(I, I.T, rtol=0, atol=1e-12 * max(1.0, float(np.abs(I).max()))):
            raise ValueError(f"payload inertia must be symmetric, got {I.tolist()}")
        ev = np.linalg.eigvalsh(I)
        if ev[0] < -1e-12 * max(1.0, float(ev[-1])) or ev[-1] > ev[0] + ev[1] + 1e-12 + 1e-9 * abs(ev[-1]):
            raise ValueError(f"payload inertia must be positive semi-definite and satisfy the triangle inequality "
                             f"(principal moments {ev.tolist()} kg m^2)")
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"payload name must be a non-empty string, got {self.name!r}")
        for a in (c, I):
            a.setflags(write=False)
        object.__setattr__(self, "mass", m)
        object.__setattr__(self, "com", c)
        object.__setattr__(self, "inertia", I)

    def _jacobians(self, theta: np.ndarray, lengths) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(J_c (..., 3, 3), J_w (..., 3, 3), R (..., 3, 3)) at theta (..., 3)."""
        T = cf.forward_kinematics(theta, lengths=lengths)
        R, p = T[..., :3, :3], T[..., :3, 3]
        Js = cf.spatial_jacobian(theta, lengths=lengths)
        Jv, Jw = Js[..., :3, :], Js[..., 3:, :]
        P = p + R @ self.com
        return Jv - _skew(P) @ Jw, Jw, R

    def torque(self, theta, dtheta, ddtheta, mounting: str = "upright", g: float = 9.81,
               lengths="default") -> np.ndarray:
        """Generalised force tau_p (..., 3) [N m] on theta that moves the payload along (theta, dtheta, ddtheta)
        against gravity (module docstring); added to the arm's own torques of eq. (15). ``lengths``: l1, l2 of
        eq. (4) (a data-file length-set name or a mapping)."""
        theta = as_vec3(theta, "theta")
        dtheta, ddtheta = as_vec3(dtheta, "dtheta"), as_vec3(ddtheta, "ddtheta")
        theta, dtheta, ddtheta = np.broadcast_arrays(theta, dtheta, ddtheta)
        Jc, Jw, R = self._jacobians(theta, lengths)
        h = DERIVATIVE_STEP
        Jc_p, Jw_p, _ = self._jacobians(theta + h * dtheta, lengths)
        Jc_m, Jw_m, _ = self._jacobians(theta - h * dtheta, lengths)
        vec = lambda A, x: np.einsum("...ij,...j->...i", A, x)  # noqa: E731
        a_c = vec(Jc, ddtheta) + vec(Jc_p - Jc_m, dtheta) / (2.0 * h)
        w = vec(Jw, dtheta)
        dw = vec(Jw, ddtheta) + vec(Jw_p - Jw_m, dtheta) / (2.0 * h)
        I = R @ self.inertia @ np.swapaxes(R, -1, -2)
        f = self.mass * (a_c - gravity_vector(mounting, g))
        n = vec(I, dw) + np.cross(w, vec(I, w))
        return vec(np.swapaxes(Jc, -1, -2), f) + vec(np.swapaxes(Jw, -1, -2), n)

    def urdf_inertial(self) -> str:
        """The ``<inertial>`` element of this body in {t} (the URDF's tool_frame link), for a plant that carries it."""
        I = self.inertia.tolist()
        c = self.com.tolist()
        return (f'<inertial>\n      <origin xyz="{c[0]!r} {c[1]!r} {c[2]!r}" rpy="0 0 0"/>\n'
                f'      <mass value="{self.mass!r}"/>\n'
                f'      <inertia ixx="{I[0][0]!r}" ixy="{I[0][1]!r}" ixz="{I[0][2]!r}" iyy="{I[1][1]!r}" '
                f'iyz="{I[1][2]!r}" izz="{I[2][2]!r}"/>\n    </inertial>')

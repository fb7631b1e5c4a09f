"""Segment inertial parameters of the Cavusoglu model, from the prior and from Table 2's pi.

The five segments (paper names; docs/conventions.md, docs/inertias.md)::

  a  forearm,        orientation theta3, pivot at the elbow E = l1 u2,  COM at E + s_a u3
  b  parallel link,  orientation theta2, pivot at D = l3 u3,            COM at D + s_b u2
  cd upper arm,      orientation theta2, fixed pivot O,                 COM at O + s_cd u2
  ef rear link,      orientation theta3, fixed pivot O,                 COM at O + s_ef u3
  g  turret,         orientation theta1, COM on the turret axis

with u2 = z, u3 = -y of the dynamics frame at the zero configuration (x lateral, y up, z forward).

A body is (mass m, COM offset s along its axis, second moments (Sx, Sy, Sz) about its COM in the
dynamics axes at theta = 0: S_i = integral of x_i^2 dm). Its inertia at the COM is
diag(Sy + Sz, Sx + Sz, Sx + Sy); it is physically consistent iff m > 0 and S > 0 (the pseudo-inertia
is positive definite; S_i > 0 is the strict triangle inequality). Every dynamic quantity of the model
depends on the bodies only through the eight base combinations (:func:`base_combinations`), so Table 2
fixes those eight numbers and 13 free values remain. The free values are chosen once by
:func:`phantom_description.inertia_solve.solve_free_values` (closest to the prior; ``phantom-description
solve-inertia --write``) and stored in the data file; :func:`bodies_from_free_values`
then gives the bodies in closed form (only + - * /), so the URDF is the same on every machine and its
base combinations equal Table 2's to rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base_parameters import PHYSICAL_NAMES, physical_combinations
from .device_data import DeviceData
from .errors import InertiaError

__all__ = [
    "Body",
    "InertiaError",
    "FREE_NAMES",
    "PHYSICAL_NAMES",
    "pi_segments",
    "base_combinations",
    "base_targets",
    "prior_bodies",
    "bodies_from_free_values",
    "stored_free_values",
    "table2_bodies",
    "table2_realisability_problems",
]

#: Margin of physical consistency: every body is at least this thick along every axis [m], i.e. each
#: second moment is at least m t^2 / 12 (a uniform slab of thickness t), so its pseudo-inertia is
#: positive definite with room to spare.
MIN_THICKNESS = 0.002
#: Lower bound of every mass [kg].
MASS_MARGIN = 1e-3

#: The 13 free values stored in the data file ([inertia_solution]).
FREE_NAMES = (
    "m_a", "s_a", "m_b", "m_cd", "m_ef",
    "Sx_a", "Sy_a", "Sz_a", "Sx_b", "Sy_b", "Sz_b", "Sx_cd", "Sx_ef",
)


@dataclass(frozen=True)
class Body:
    """A segment: mass [kg], COM offset s along its axis [m], second moments at the COM [kg m^2]."""

    name: str
    mass: float
    s: float
    second_moments: tuple[float, float, float]

    @property
    def inertia_com(self) -> np.ndarray:
        """3x3 inertia at the COM in the dynamics axes at theta = 0 (x lateral, y up, z forward)."""
        sx, sy, sz = self.second_moments
        return np.diag([sy + sz, sx + sz, sx + sy])

    @property
    def second_moment_margin(self) -> float:
        """Smallest admissible second moment [kg m^2]: that of a slab MIN_THICKNESS thick."""
        return max(self.mass, 0.0) * MIN_THICKNESS**2 / 12.0

    def check_physical(self) -> None:
        """Raise :class:`InertiaError` unless m > 0 and every second moment exceeds the margin."""
        if not all(math.isfinite(v) for v in (self.mass, self.s, *self.second_moments)):
            raise InertiaError(f"segment {self.name}: non-finite inertial parameter {self}")
        if self.mass <= 0.0:
            raise InertiaError(f"segment {self.name}: mass must be positive, got {self.mass} kg")
        margin = self.second_moment_margin
        for axis, v in zip("xyz", self.second_moments):
            if v <= margin:
                raise InertiaError(
                    f"segment {self.name}: second moment S{axis} = {v:.3e} kg m^2 is not above the margin "
                    f"{margin:.3e} of a {MIN_THICKNESS * 1e3:g} mm slab (inertia at the COM would break or touch the triangle inequality)")


# ------------------------------------------------------------------------------------------------------------
# Bodies -> the paper's pi (eq. 10a-10l, generalised to a free COM offset s) and the base combinations.


def _point_masses(bodies: dict[str, Body], lengths: dict[str, float]) -> list[tuple[float, float, float]]:
    """(m, alpha, beta) of each segment's COM = O + alpha u2 + beta u3 (the turret's lies on the axis)."""
    a, b, cd, ef = (bodies[k] for k in ("a", "b", "cd", "ef"))
    return [(a.mass, lengths["l1"], a.s), (b.mass, b.s, lengths["l3"]), (cd.mass, cd.s, 0.0), (ef.mass, 0.0, ef.s)]


def pi_segments(bodies: dict[str, Body], lengths: dict[str, float], g: float) -> np.ndarray:
    """The 12 dynamic parameters of eq. (10a)-(10l) of the given bodies.

    The paper's definitions, with a and b about their COM, cd and ef about the pivot O, and the COM
    offsets free (the paper's s_a = l2/2, s_b = l1/2, s_cd = -l4, s_ef = -l5 give (10h)-(10l) verbatim).
    """
    a, b, cd, ef = (bodies[k] for k in ("a", "b", "cd", "ef"))
    l1, l3 = lengths["l1"], lengths["l3"]

    def about_pivot(body: Body, axis: int) -> np.ndarray:  # parallel axis along the body's axis
        d = np.zeros(3)
        d[axis] = body.s
        return body.inertia_com + body.mass * (d @ d * np.eye(3) - np.outer(d, d))

    i_a, i_b = a.inertia_com, b.inertia_com
    i_cd, i_ef = about_pivot(cd, 2), about_pivot(ef, 1)
    i_g = bodies["g"].inertia_com
    return np.array([
        i_a[0, 0] + i_ef[0, 0],                       # (10a)
        0.5 * (i_a[1, 1] + i_ef[1, 1]),               # (10b)
        0.5 * (i_a[2, 2] + i_ef[2, 2]),               # (10c)
        i_b[0, 0] + i_cd[0, 0],                       # (10d)
        0.5 * (i_b[1, 1] + i_cd[1, 1]),               # (10e)
        0.5 * (i_b[2, 2] + i_cd[2, 2]),               # (10f)
        i_g[1, 1],                                    # (10g)
        0.5 * a.mass * l1**2 + 0.5 * b.mass * b.s**2,  # (10h)
        0.5 * a.mass * a.s**2 + 0.5 * b.mass * l3**2,  # (10i)
        a.mass * l1 * a.s + b.mass * b.s * l3,        # (10j)
        g * (a.mass * l1 + b.mass * b.s + cd.mass * cd.s),  # (10k); paper: s_cd = -l4
        g * (a.mass * a.s + b.mass * l3 + ef.mass * ef.s),  # (10l); paper: s_ef = -l5
    ])


def base_combinations(pi12) -> np.ndarray:
    """The eight identifiable combinations of pi (..., 12 or 18) in the physical basis PHYSICAL_NAMES.

    S3z, S3y: sums of Sz resp. Sy (+ sum m beta^2) of the theta3 segments; S2z (+ sum m alpha^2), S2y: of the
    theta2 segments; SA: sum of Sx + turret Iyy; pi10, pi11, pi12. One implementation:
    phantom_description.base_parameters.physical_combinations (derivation in docs/inertias.md).
    """
    return physical_combinations(pi12)


def base_targets(data: DeviceData) -> np.ndarray:
    """Table 2's base combinations (:func:`base_combinations` of pi1..pi12)."""
    return base_combinations(data.pi_table2[:12])


# ------------------------------------------------------------------------------------------------------------
# The prior (Cavusoglu et al.) made consistent: shift cd and ef to their COM, project onto S >= margin.


def _second_moments(inertia_diag) -> np.ndarray:
    ixx, iyy, izz = inertia_diag
    return 0.5 * np.array([iyy + izz - ixx, ixx + izz - iyy, ixx + iyy - izz])


def prior_bodies(data: DeviceData, length_set: str = "default", project: bool = True) -> dict[str, Body]:
    """The prior segments as bodies, COM offsets as in the paper (s_a = l2/2, s_b = l1/2, s_cd = -l4, s_ef = -l5).

    cd and ef are printed about the pivot O; they are shifted to their COM (parallel axis theorem).
    As printed, cd and ef break the triangle inequality (S_x < 0); with ``project`` each second moment is
    clipped to the margin (the nearest consistent body in S), otherwise they are returned as they are.
    The turret has no published mass or full inertia: its mass is mahilab's CAD mass, its Iyy Cavusoglu's,
    and Sx = Sz = Iyy/2, Sy = Iyy/4 (a squat drum about the vertical axis; none of these enters the dynamics
    except Iyy).
    """
    L = data.lengths(length_set)
    s = {"a": L["l2"] / 2, "b": L["l1"] / 2, "cd": -L["l4"], "ef": -L["l5"]}
    axis = {"cd": 2, "ef": 1}
    out = {}
    for name in ("a", "b", "cd", "ef"):
        m, inertia, about = data.prior_segment(name)
        if about == "pivot":
            d = np.zeros(3)
            d[axis.get(name, 2)] = s[name]
            inertia = inertia - m * (d @ d - d**2)
        if np.any(inertia <= 0.0):
            raise InertiaError(
                f"non-physical prior: segment {name} has inertia {inertia} kg m^2 about its COM after the "
                f"parallel-axis shift by s = {s[name]} m; its mass, COM offset and inertia about the pivot disagree")
        sm = _second_moments(inertia)
        if project:
            sm = np.maximum(sm, 2 * m * MIN_THICKNESS**2 / 12.0)
        out[name] = Body(name, m, s[name], tuple(float(v) for v in sm))
    m_g, iyy_g = data.turret_prior
    out["g"] = Body("g", m_g, 0.0, (iyy_g / 2, iyy_g / 4, iyy_g / 2))
    return out


# ------------------------------------------------------------------------------------------------------------
# Table 2 -> bodies: closed form from the 13 free values.


def bodies_from_free_values(free: dict[str, float], targets, lengths: dict[str, float], g: float,
                            turret_mass: float, check: bool = True) -> dict[str, Body]:
    """Bodies whose base combinations equal ``targets`` (PHYSICAL_NAMES order) exactly, in closed form.

    Dependent values: s_b from pi10, s_cd from pi11, s_ef from pi12, Sz_ef from S3z, Sy_ef from S3y,
    Sz_cd from S2z, Sy_cd from S2y, and the turret's Iyy from SA. Raises :class:`InertiaError` when a
    resulting body is not physical (then no physical bodies with these free values realise the targets).
    """
    missing = [k for k in FREE_NAMES if k not in free]
    if missing:
        raise InertiaError(f"free values missing: {missing}")
    f = {k: float(free[k]) for k in FREE_NAMES}
    if not all(math.isfinite(v) for v in f.values()):
        raise InertiaError(f"free values must be finite: {f}")
    for k in ("m_a", "m_b", "m_cd", "m_ef"):
        if check and f[k] <= 0.0:
            raise InertiaError(f"free value {k} must be a positive mass, got {f[k]}")
    t = np.asarray(targets, dtype=float)
    if t.shape != (8,) or not np.all(np.isfinite(t)):
        raise InertiaError(f"targets must be 8 finite base combinations, got {t}")
    s3z, s3y, s2z, s2y, sa, p10, p11, p12 = (float(v) for v in t)
    l1, l3 = lengths["l1"], lengths["l3"]
    m_a, s_a, m_b, m_cd, m_ef = f["m_a"], f["s_a"], f["m_b"], f["m_cd"], f["m_ef"]
    s_b = (p10 - m_a * l1 * s_a) / (m_b * l3)
    s_cd = (p11 / g - m_a * l1 - m_b * s_b) / m_cd
    s_ef = (p12 / g - m_a * s_a - m_b * l3) / m_ef
    sum_m_beta2 = m_a * s_a**2 + m_b * l3**2 + m_ef * s_ef**2
    sum_m_alpha2 = m_a * l1**2 + m_b * s_b**2 + m_cd * s_cd**2
    sz_ef = s3z - f["Sz_a"]
    sy_ef = s3y - sum_m_beta2 - f["Sy_a"]
    sz_cd = s2z - sum_m_alpha2 - f["Sz_b"]
    sy_cd = s2y - f["Sy_b"]
    iyy_g = sa - f["Sx_a"] - f["Sx_b"] - f["Sx_cd"] - f["Sx_ef"]
    bodies = {
        "a": Body("a", m_a, s_a, (f["Sx_a"], f["Sy_a"], f["Sz_a"])),
        "b": Body("b", m_b, s_b, (f["Sx_b"], f["Sy_b"], f["Sz_b"])),
        "cd": Body("cd", m_cd, s_cd, (f["Sx_cd"], sy_cd, sz_cd)),
        "ef": Body("ef", m_ef, s_ef, (f["Sx_ef"], sy_ef, sz_ef)),
        "g": Body("g", turret_mass, 0.0, (iyy_g / 2, iyy_g / 4, iyy_g / 2)),
    }
    if check:
        for body in bodies.values():
            body.check_physical()
    return bodies


def _free_of(bodies: dict[str, Body]) -> dict[str, float]:
    a, b, cd, ef = (bodies[k] for k in ("a", "b", "cd", "ef"))
    return dict(zip(FREE_NAMES, (a.mass, a.s, b.mass, cd.mass, ef.mass, *a.second_moments,
                                 *b.second_moments, cd.second_moments[0], ef.second_moments[0])))


def _check_targets_realisable(t: np.ndarray, label: str = "Table 2") -> None:
    """Raise unless the five second-moment combinations are positive (``label`` names the pi in the message)."""
    names_positive = {"S3z": t[0], "S2y": t[3], "SA": t[4], "S3y": t[1], "S2z": t[2]}
    for name, v in names_positive.items():
        if not v > 0.0:
            raise InertiaError(
                f"{label} is not realisable by physical bodies: base combination {name} = {v:.4e} must be positive "
                "(it is a sum of second moments of mass)")


def stored_free_values(data: DeviceData) -> dict[str, float]:
    """The free values stored in the data file's [inertia_solution] (SI), validated."""
    return {k: float(data.quantity(f"inertia_solution.{k}", unit=_free_unit(k))) for k in FREE_NAMES}


def table2_bodies(data: DeviceData, length_set: str = "default") -> dict[str, Body]:
    """The bodies written into the URDF: Table 2's base combinations with the stored free values."""
    L = data.lengths(length_set)
    if not L["l3"] < min(L["l1"], L["l2"]):
        raise InertiaError(
            f"inconsistent lengths ({length_set}): the rear link l3 = {L['l3']} m must be shorter than the upper "
            f"arm l1 = {L['l1']} m and the forearm l2 = {L['l2']} m (the parallel link meets the forearm l3 from "
            "the elbow)")
    t = base_targets(data)
    _check_targets_realisable(t)
    prior_bodies(data, length_set)  # validates the prior
    try:
        return bodies_from_free_values(stored_free_values(data), t, L, data.g, data.turret_prior[0])
    except InertiaError as e:
        raise InertiaError(f"{e}. The stored free values do not give physical bodies for this pi: re-solve with "
                           "`phantom-description solve-inertia --write` (or this pi is not realisable)") from None


def table2_realisability_problems(pi12) -> list[str]:
    """Reasons why ``pi`` cannot be realised parameter by parameter under the paper's segment definitions.

    Each of pi1 (a, ef), pi4 (b, cd) is a sum of I_xx of two bodies, whose I_yy + I_zz sum to 2 pi2 + 2 pi3
    (resp. 2 pi5 + 2 pi6). The triangle inequality I_xx <= I_yy + I_zz holds for the second-moment tensor of
    any mass distribution about any point, so pi1 <= 2 pi2 + 2 pi3 and pi4 <= 2 pi5 + 2 pi6 are necessary.
    """
    p = np.asarray(pi12, dtype=float)
    out = []
    if p[0] > 2 * p[1] + 2 * p[2]:
        out.append(f"pi1 = {p[0]:.6g} > 2 pi2 + 2 pi3 = {2 * p[1] + 2 * p[2]:.6g}: segments a + ef break the "
                   "triangle inequality")
    if p[3] > 2 * p[4] + 2 * p[5]:
        out.append(f"pi4 = {p[3]:.6g} > 2 pi5 + 2 pi6 = {2 * p[4] + 2 * p[5]:.6g}: segments b + cd break the "
                   "triangle inequality")
    return out


def _free_unit(name: str) -> str:
    return "kg" if name.startswith("m_") else "m" if name.startswith("s_") else "kg m^2"

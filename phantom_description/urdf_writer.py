"""Generate the Premium 1.5 URDF from the data file, through the D-H chain of Table 1.

Tree (q = (theta1, theta2, theta3 - theta2), docs/conventions.md)::

  base_link -> spatial_frame (fixed; the paper's {s})
  base_link -> turret_joint (q1) -> turret -> shoulder_joint (q2) -> upper_arm
       upper_arm -> elbow_joint (q3) -> forearm -> tool_frame_joint (fixed) -> tool_frame (the paper's {t})
       upper_arm -> rear_link_joint (mimic elbow, +1) -> rear_link      (absolute angle theta3)
       rear_link -> parallel_link_joint (mimic elbow, -1) -> parallel_link  (absolute angle theta2)

The gimbal variant (``gimbal=True``, :func:`gimbal_links_xml`, :func:`gimbal_joints_xml`) adds the stylus gimbal
(phantom_description.gimbal) at the tool point, its axes meeting there::

       forearm -> yaw_joint -> yaw_link -> pitch_joint -> pitch_link -> roll_joint -> stylus
       stylus -> stylus_frame_joint (fixed) -> stylus_frame   (= tool_frame at gimbal zero)

The parallelogram closes: the parallel link's far end (l1 along it) is the forearm's point at l3 from the
elbow. Inertials are Table 2's bodies (phantom_description.inertia.table2_bodies). Output is deterministic:
every rotation is an exact axis permutation (Table 1's angles are multiples of 90 deg), so only + - * /
touch the numbers, and floats are written with repr (shortest round-trip form).
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import __version__
from .actuation import load_actuation
from .device_data import DeviceData, load_device_data
from .errors import ArgumentTypeError
from .geometry import MATERIALS, Primitive, gimbal_link_primitives, link_primitives
from .inertia import Body, table2_bodies
from .kinematics import dh_rows

__all__ = ["URDF_NAME", "ROBOT_NAME", "FRAME_LINKS", "generate_urdf", "check_prefix", "joint_limits", "LinkFrames",
           "link_frames_zero", "gimbal_frames_zero", "gimbal_inertials", "gimbal_links_xml", "gimbal_joints_xml",
           "gimbal_header_lines", "check_gimbal_mass"]

from .paths import URDF_NAME

ROBOT_NAME = "phantom_premium_1_5"
#: Which body of the Cavusoglu model each moving link carries.
LINK_BODY = {"turret": "g", "upper_arm": "cd", "forearm": "a", "rear_link": "ef", "parallel_link": "b"}
#: Links that carry no body: an explicit massless <inertial> keeps simulators from inventing one (PyBullet
#: gives a link without <inertial> 1 kg and unit inertia; urchin reports 1 kg); Pinocchio, Drake and MuJoCo
#: add nothing for it.
FRAME_LINKS = ("base_link", "spatial_frame", "tool_frame")
#: MuJoCo's URDF import reads this <mujoco> element of <robot>: fusestatic="false" keeps the fixed links
#: (spatial_frame, tool_frame) as named bodies instead of merging them into their parents. Other URDF tools
#: ignore unknown elements (urdfdom, Pinocchio, yourdfpy, Drake and PyBullet are tested with it).
MUJOCO_COMPILER = {"fusestatic": "false"}
_PREFIX = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


# --- exact rigid transforms ------------------------------------------------------------------------------


def _quarter_turns(angle: float, what: str) -> int:
    k = angle / (math.pi / 2)
    if abs(k - round(k)) > 1e-12:
        raise ValueError(f"{what} = {math.degrees(angle)} deg is not a multiple of 90 deg; the URDF writer "
                         "needs exact axis-permutation rotations")
    return int(round(k)) % 4


_CS = {0: (1.0, 0.0), 1: (0.0, 1.0), 2: (-1.0, 0.0), 3: (0.0, -1.0)}


def _rot(axis: str, turns: int) -> np.ndarray:
    c, s = _CS[turns % 4]
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=float)
    if axis == "z":
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=float)
    raise ValueError(axis)


def _tf(R: np.ndarray | None = None, p=(0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = p
    return T


def _dh_exact(alpha: float, a: float, theta: float, d: float, what: str) -> np.ndarray:
    """Modified D-H transform (eq. 1 corrected) with exact quarter-turn rotations."""
    return (_tf(_rot("x", _quarter_turns(alpha, f"{what} alpha"))) @ _tf(p=(a, 0, 0))
            @ _tf(_rot("z", _quarter_turns(theta, f"{what} theta offset"))) @ _tf(p=(0, 0, d)))


#: base_link (REP-103) axes of the spatial frame's axes: x_s -> y_b, y_s -> z_b, z_s -> x_b.
R_BASE_SPATIAL = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class LinkFrames:
    """Joint origins (parent -> child at q = 0) and link poses at q = 0 in the dynamics frame at O."""

    origins: dict[str, np.ndarray]
    in_dynamics: dict[str, np.ndarray]


def link_frames_zero(data: DeviceData, length_set: str = "default") -> LinkFrames:
    """Joint origins from Table 1 and every link's pose at q = 0 in the dynamics frame (docs/conventions.md)."""
    L = data.lengths(length_set)
    rows = dh_rows(data, length_set)
    specs = data.dh_rows
    T = [_dh_exact(r.alpha, r.a, r.theta, r.d, f"Table 1 row {s.frame}") for r, s in zip(rows, specs)]
    T_s0, T_01, T_12, T_23, T_3t = T
    if _quarter_turns(rows[3].alpha, "elbow alpha") != 0:
        raise ValueError("the elbow axis must be parallel to the shoulder axis (Table 1 row 3 alpha = 0)")
    p_s = (L["l1"], 0.0, data.shoulder_height - L["l2"])
    T_bs = _tf(R_BASE_SPATIAL, p_s)
    rear = _tf(_rot("z", _quarter_turns(rows[3].theta, "elbow offset")))      # elbow origin without a_2
    parallel = _tf(p=(L["l3"], 0, 0)) @ _tf(_rot("z", -_quarter_turns(rows[3].theta, "elbow offset")))
    origins = {
        "spatial_frame_joint": T_bs,
        "turret_joint": T_bs @ T_s0 @ T_01,
        "shoulder_joint": T_12,
        "elbow_joint": T_23,
        "tool_frame_joint": T_3t,
        "rear_link_joint": rear,
        "parallel_link_joint": parallel,
    }
    T_Ds = _tf(p=(0.0, -L["l2"], L["l1"]))  # {s} origin seen from O, axes of {s}
    T_Db = T_Ds @ np.linalg.inv(T_bs)
    poses = {"base_link": T_Db, "spatial_frame": T_Ds}
    poses["turret"] = T_Db @ origins["turret_joint"]
    poses["upper_arm"] = poses["turret"] @ T_12
    poses["forearm"] = poses["upper_arm"] @ T_23
    poses["tool_frame"] = poses["forearm"] @ T_3t
    poses["rear_link"] = poses["upper_arm"] @ rear
    poses["parallel_link"] = poses["rear_link"] @ parallel
    poses = {k: np.round(v, 15) + 0.0 for k, v in poses.items()}  # exact: entries are sums of lengths
    return LinkFrames(origins, poses)


# --- limits ------------------------------------------------------------------------------------------------


def joint_limits(data: DeviceData) -> dict[str, dict[str, float]]:
    """Position, effort and velocity limits of the URDF's joints (q coordinates), and how they follow.

    Position: q1 = theta1 and q2 = theta2 from the estimated ranges; q3 = theta3 - theta2 from the
    parallelogram limit (-65 deg <= q3 <= 55 deg). The theta3 range itself is not a URDF joint limit and
    is enforced in Python (phantom_pin). Effort: continuous (nominal) motor torque times the transmission
    ratio gives tau_theta limits L_i; since tau_theta2 = tau_q2 - tau_q3 and tau_theta3 = tau_q3, the box
    |tau_q2| <= L2/2, |tau_q3| <= L3/2 is the largest symmetric box that keeps both motors within L.
    Velocity: no-load motor speed over the ratio gives V_i; dtheta3 = dq2 + dq3, so |dq2|, |dq3| <= V/2.
    """
    lim = data.theta_limits
    par = data.parallelogram_limits  # theta2 - theta3
    act = load_actuation(data)  # per theta joint: ratio x motor torque, motor speed / ratio
    L, V = act.continuous_torque, act.no_load_speed
    return {
        "turret_joint": {"lower": lim[0, 0], "upper": lim[0, 1], "effort": L[0], "velocity": V[0]},
        "shoulder_joint": {"lower": lim[1, 0], "upper": lim[1, 1], "effort": min(L[1], L[2]) / 2,
                           "velocity": min(V[1], V[2]) / 2},
        "elbow_joint": {"lower": -par[1], "upper": -par[0], "effort": min(L[1], L[2]) / 2,
                        "velocity": min(V[1], V[2]) / 2},
    }


# --- XML -------------------------------------------------------------------------------------------------


def _f(x: float) -> str:
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"non-finite number in URDF: {x}")
    if x == 0.0:
        return "0"
    r = repr(x)
    return r[:-2] if r.endswith(".0") else r


def _v(xs) -> str:
    return " ".join(_f(x) for x in xs)


def _rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) of an exact rotation."""
    R = np.round(R, 12) + 0.0
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if abs(abs(R[2, 0]) - 1.0) < 1e-12:  # gimbal lock: put everything in yaw
        return 0.0, pitch, math.atan2(-R[0, 1], R[1, 1])
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def _origin(T: np.ndarray) -> str:
    p = np.round(T[:3, 3], 15) + 0.0
    return f'<origin xyz="{_v(p)}" rpy="{_v(_rpy(T[:3, :3]))}"/>'


#: Rotations taking a primitive's z axis (URDF cylinders) to the named axis: identity, Ry(90), Rx(-90).
_AXIS_ROT = {"z": np.eye(3), "x": np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]]),
             "y": np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])}


def _geometry(p: Primitive) -> str:
    if p.kind == "box":
        return f'<box size="{_v(p.size)}"/>'
    if p.kind == "cylinder":
        return f'<cylinder radius="{_f(p.size[0])}" length="{_f(p.size[1])}"/>'
    return f'<sphere radius="{_f(p.size[0])}"/>'


def _shape_xml(p: Primitive, T_D_link: np.ndarray, ind: str, prefix: str = "") -> list[str]:
    T = primitive_pose(p, T_D_link)
    geo = _geometry(p)
    name = prefix + p.name
    return [
        f'{ind}<visual name="{name}">', f"{ind}  {_origin(T)}", f"{ind}  <geometry>{geo}</geometry>",
        f'{ind}  <material name="{prefix}{p.material}"/>', f"{ind}</visual>",
        f'{ind}<collision name="{name}">', f"{ind}  {_origin(T)}", f"{ind}  <geometry>{geo}</geometry>",
        f"{ind}</collision>",
    ]


def _body_com_dynamics(body: Body, link: str, L: dict[str, float]) -> np.ndarray:
    """COM of a segment in the dynamics frame at q = 0 (inertia module docstring)."""
    return {
        "turret": np.zeros(3),
        "upper_arm": np.array([0.0, 0.0, body.s]),
        "rear_link": np.array([0.0, -body.s, 0.0]),
        "forearm": np.array([0.0, -body.s, L["l1"]]),
        "parallel_link": np.array([0.0, -L["l3"], body.s]),
    }[link]


def _massless_inertial_xml(ind: str) -> list[str]:
    return [f"{ind}<inertial>", f'{ind}  <origin xyz="0 0 0" rpy="0 0 0"/>', f'{ind}  <mass value="0"/>',
            f'{ind}  <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>', f"{ind}</inertial>"]


def link_inertial(body: Body, link: str, T_D_link: np.ndarray, L: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """COM (3,) [m] and inertia about the COM (3, 3) [kg m^2] of a segment body in its link's frame."""
    R, p = T_D_link[:3, :3], T_D_link[:3, 3]
    com = R.T @ (_body_com_dynamics(body, link, L) - p) + 0.0
    return com, R.T @ body.inertia_com @ R + 0.0


def primitive_pose(p: Primitive, T_D_link: np.ndarray) -> np.ndarray:
    """Pose (4x4) of a primitive in its link's frame; a cylinder's axis is the pose's z axis."""
    return np.linalg.inv(T_D_link) @ _tf(_AXIS_ROT[p.axis], p.centre)


def _inertial_xml(body: Body, link: str, T_D_link: np.ndarray, L: dict[str, float], ind: str) -> list[str]:
    com, i = link_inertial(body, link, T_D_link, L)
    return [
        f"{ind}<inertial>",
        f'{ind}  <origin xyz="{_v(com)}" rpy="0 0 0"/>',
        f'{ind}  <mass value="{_f(body.mass)}"/>',
        f'{ind}  <inertia ixx="{_f(i[0, 0])}" ixy="{_f(i[0, 1])}" ixz="{_f(i[0, 2])}" '
        f'iyy="{_f(i[1, 1])}" iyz="{_f(i[1, 2])}" izz="{_f(i[2, 2])}"/>',
        f"{ind}</inertial>",
    ]


_JOINTS = [  # name, type, parent, child, mimic multiplier
    ("spatial_frame_joint", "fixed", "base_link", "spatial_frame", None),
    ("turret_joint", "revolute", "base_link", "turret", None),
    ("shoulder_joint", "revolute", "turret", "upper_arm", None),
    ("elbow_joint", "revolute", "upper_arm", "forearm", None),
    ("tool_frame_joint", "fixed", "forearm", "tool_frame", None),
    ("rear_link_joint", "revolute", "upper_arm", "rear_link", 1.0),
    ("parallel_link_joint", "revolute", "rear_link", "parallel_link", -1.0),
]
_LINK_ORDER = ["base_link", "spatial_frame", "turret", "upper_arm", "forearm", "tool_frame", "rear_link",
               "parallel_link"]


def _header(data: DeviceData, inertials_note: str | None = None) -> list[str]:
    digest = hashlib.sha256(Path(data.path).read_bytes()).hexdigest() if data.path else "unknown"
    return [
        '<?xml version="1.0"?>',
        "<!--",
        f"  GENERATED FILE, do not edit. Written by phantom_description.urdf_writer (phantom-premium {__version__})",
        "  with `phantom-description generate`, from the data file phantom_description/data/premium_1_5.toml",
        f"  (sha256 {digest}).",
        "  Kinematics: the paper's Table 1 (modified D-H). Joint coordinates q = (theta1, theta2, theta3 - theta2);",
        "  rear_link and parallel_link follow the elbow through <mimic> (+1, -1): the parallelogram is exact.",
        "  Frames: base_link REP-103 (z up); spatial_frame = the paper's {s} (y up); tool_frame = the paper's {t}.",
        "  Inertials: " + (inertials_note or "bodies realising Table 2's base parameters exactly, physically "
                           "consistent (docs/inertias.md)") + ";",
        "  the frame links carry an explicit massless <inertial> (no simulator invents a 1 kg body for them).",
        "  Collision = visual primitives, free of self-contact inside the joint limits (docs/tools.md).",
        "  <mujoco><compiler fusestatic=\"false\"/></mujoco>: MuJoCo's URDF import keeps the named frames.",
        "  Limits: q3 range = parallelogram limit; the theta3 range is enforced in Python (phantom_pin). Effort and",
        "  velocity: a box in q that keeps every motor within its continuous torque / no-load speed (docs/limits.md).",
        *(("  No <dynamics>: Table 2's friction acts on the motor angles theta (theta3 is not a URDF joint) and its",
           "  viscous values are negative; phantom_pin applies it (docs/friction.md).")
          if np.any(data.pi_table2[15:18] < 0.0) else
          ("  No <dynamics>: the friction acts on the motor angles theta (theta3 is not a URDF joint, and viscous",
           "  friction on theta3 is a 2 x 2 damping in q); phantom_pin applies it (docs/friction.md).")),
        "-->",
    ]


def check_prefix(prefix: str) -> str:
    """``prefix`` checked as a name prefix ('' or letters, digits, underscores, not starting with a digit)."""
    if not isinstance(prefix, str):
        raise ArgumentTypeError(f"prefix must be a str, got {type(prefix).__name__}")
    if prefix and not _PREFIX.fullmatch(prefix):
        raise ValueError(f"prefix must be empty or letters, digits and underscores not starting with a digit "
                         f"(e.g. 'left_'), got {prefix!r}")
    return prefix


class ArmParts(NamedTuple):
    """What both writers (URDF and MJCF) build from the device data before writing a line."""

    lengths: dict[str, float]  # the D-H lengths [m] of the length set
    frames: LinkFrames  # every link's frame at theta = 0
    bodies: dict[str, Body]  # Table 2's five bodies (phantom_description.inertia)
    primitives: dict[str, list[Primitive]]  # the visual and collision shapes per link
    limits: dict  # the joints' limits (joint_limits)
    gimbal_data: object | None  # the gimbal's data file (gimbal=True), else None
    gimbal_mass: float | None  # the gimbal's mass [kg] checked, or None (token masses)


def arm_parts(data: DeviceData, length_set: str = "default", gimbal: bool = False, gimbal_mass: float | None = None,
              gimbal_data=None) -> ArmParts:
    """The parts of the description (:class:`ArmParts`), the arguments checked as generate_urdf's and
    generate_mjcf's: ``gimbal`` a bool, ``gimbal_mass`` only with the gimbal, within (0, 1] kg."""
    if not isinstance(gimbal, bool):
        raise ArgumentTypeError(f"gimbal must be True or False, got {gimbal!r}")
    if gimbal_mass is not None and not gimbal:
        raise ValueError("gimbal_mass is the stylus gimbal's mass: it needs gimbal=True")
    L = data.lengths(length_set)
    gdata = None
    if gimbal:
        from .gimbal import load_gimbal_data

        gdata = gimbal_data or load_gimbal_data()
        gimbal_mass = check_gimbal_mass(gimbal_mass)
        prims = gimbal_link_primitives(L, data.shoulder_height, gdata)
    else:
        prims = link_primitives(L, data.shoulder_height)
    return ArmParts(L, link_frames_zero(data, length_set), table2_bodies(data, length_set), prims, joint_limits(data),
                    gdata, gimbal_mass)


def generate_urdf(data: DeviceData | None = None, length_set: str = "default", *, prefix: str = "",
                  inertials_note: str | None = None, gimbal: bool = False, gimbal_mass: float | None = None,
                  gimbal_data=None) -> str:
    """The URDF text (deterministic) for the device data; raises on non-physical or inconsistent input.

    ``prefix`` (e.g. ``"left_"``) goes before the robot's name and every link, joint, geometry and material
    name, so several arms can share a scene (bimanual setups, a master beside its slave).
    ``inertials_note``: the header's line on where the inertials come from, for a data set other than the
    packaged one (e.g. an identified device, phantom_pin.identification.files).
    ``gimbal=True``: the gimbal variant (module docstring; data: ``gimbal_data``, a
    phantom_description.gimbal.GimbalData, default the packaged file); ``gimbal_mass`` [kg]: the gimbal's mass on
    the stylus (:func:`gimbal_inertials`; default None: the token mass on every gimbal body, Table 2 unchanged).
    """
    data = data or load_device_data()
    P = check_prefix(prefix)
    L, frames, bodies, prims, limits, gdata, gimbal_mass = arm_parts(data, length_set, gimbal, gimbal_mass,
                                                                     gimbal_data)
    compiler = " ".join(f'{k}="{v}"' for k, v in MUJOCO_COMPILER.items())
    header = _header(data, inertials_note)
    if gimbal:
        header[-1:-1] = gimbal_header_lines(gdata, gimbal_mass)
    out = header + [f'<robot name="{P}{ROBOT_NAME}">', f"  <mujoco><compiler {compiler}/></mujoco>"]
    for name, rgba in MATERIALS.items():
        out.append(f'  <material name="{P}{name}"><color rgba="{_v(rgba)}"/></material>')
    for link in _LINK_ORDER:
        out.append(f'  <link name="{P}{link}">')
        if link in LINK_BODY:
            out += _inertial_xml(bodies[LINK_BODY[link]], link, frames.in_dynamics[link], L, "    ")
        else:
            out += _massless_inertial_xml("    ")
        for p in prims.get(link, []):
            out += _shape_xml(p, frames.in_dynamics[link], "    ", P)
        out.append("  </link>")
    if gimbal:
        out += gimbal_links_xml(frames, gdata, prims, gimbal_mass, P)
    for name, kind, parent, child, mimic in _JOINTS:
        out.append(f'  <joint name="{P}{name}" type="{kind}">')
        out.append(f'    <parent link="{P}{parent}"/>')
        out.append(f'    <child link="{P}{child}"/>')
        out.append(f"    {_origin(frames.origins[name])}")
        if kind == "revolute":
            out.append('    <axis xyz="0 0 1"/>')
            lim = limits["elbow_joint" if mimic else name]
            lo, hi = (lim["lower"], lim["upper"]) if mimic != -1.0 else (-lim["upper"], -lim["lower"])
            effort = 0.0 if mimic else lim["effort"]
            out.append(f'    <limit lower="{_f(lo)}" upper="{_f(hi)}" effort="{_f(effort)}" '
                       f'velocity="{_f(lim["velocity"])}"/>')
            if mimic:
                out.append(f'    <mimic joint="{P}elbow_joint" multiplier="{_f(mimic)}" offset="0"/>')
        out.append("  </joint>")
    if gimbal:
        out += gimbal_joints_xml(frames, gdata, P)
    out.append("</robot>")
    return "\n".join(out) + "\n"


# --- the stylus gimbal (the variant: gimbal=True) ---------------------------------------------------------


def check_gimbal_mass(mass) -> float | None:
    """``mass`` [kg] of the gimbal (None: the token mass of the data file) checked: positive, finite, below 1 kg."""
    if mass is None:
        return None
    from .checks import as_positive_float

    return as_positive_float(mass, "gimbal_mass", "kg", maximum=1.0)


def gimbal_frames_zero(frames: LinkFrames, gimbal) -> LinkFrames:
    """The gimbal's joint origins (parent -> child at q = 0, gimbal = 0) and link poses in the dynamics frame.

    Every gimbal link (yaw_link, pitch_link, stylus, stylus_frame) has the axes of {t} and its origin at the axes'
    intersection (``gimbal.intersection`` in {t}); yaw_joint hangs on the forearm at the tool frame's pose moved
    to that point, the others coincide with their parents at gimbal zero."""
    from .gimbal import GIMBAL_LINKS, STYLUS_FRAME

    T_i = _tf(p=np.asarray(gimbal.intersection, dtype=float))
    origins = {"yaw_joint": frames.origins["tool_frame_joint"] @ T_i, "pitch_joint": np.eye(4), "roll_joint": np.eye(4),
               "stylus_frame_joint": np.eye(4)}
    pose = np.round(frames.in_dynamics["tool_frame"] @ T_i, 15) + 0.0
    return LinkFrames(origins, {link: pose for link in (*GIMBAL_LINKS, STYLUS_FRAME)})


def gimbal_inertials(gimbal, mass: float | None = None) -> dict[str, tuple[float, np.ndarray, np.ndarray]]:
    """(mass [kg], COM (3,) [m], inertia about the COM (3, 3) [kg m^2]) of each gimbal link, in its frame.

    Default (``mass`` None): the data file's token mass on each of yaw_link, pitch_link and stylus, at the axes'
    intersection, isotropic inertia (simulators refuse massless moving bodies; Table 2 unchanged, data file).
    ``mass``: the gimbal's mass on the stylus, its COM at the axes' intersection (a balanced gimbal: the arm then
    feels it as a point mass at the tool point), the inertia of a solid cylinder of the stylus's length and radius
    about its centre (z along the stylus: M (3 r^2 + L^2) / 12 across, M r^2 / 2 along); yaw_link and pitch_link
    keep the token.
    """
    from .gimbal import GIMBAL_LINKS

    token = (gimbal.token_mass, np.zeros(3), gimbal.token_inertia * np.eye(3))
    out = {link: token for link in GIMBAL_LINKS}
    if mass is not None:
        L, r = gimbal.stylus_length, gimbal.stylus_radius
        across = mass * (3.0 * r * r + L * L) / 12.0
        out["stylus"] = (float(mass), np.zeros(3), np.diag([across, across, 0.5 * mass * r * r]))
    return out


def gimbal_header_lines(gimbal, mass: float | None) -> list[str]:
    """The header's lines on the gimbal variant (its data file and digest, its masses)."""
    digest = hashlib.sha256(Path(gimbal.path).read_bytes()).hexdigest() if gimbal.path else "unknown"
    what = (f"the stylus {_f(mass)} kg (the gimbal mass option), its COM at the axes' intersection; yaw and pitch links"
            if mass is not None else "every gimbal body")
    return [
        "  Gimbal variant: passive yaw_joint (about the forearm), pitch_joint, roll_joint (about the stylus), the",
        "  three axes meeting at the tool point (kinematics and dynamics of the arm unchanged); angles = OpenHaptics'",
        "  gimbal angles (docs/conventions.md); stylus_frame = tool_frame at gimbal zero. Data file",
        "  phantom_description/data/premium_1_5_gimbal.toml (sha256",
        f"  {digest}): ranges, geometry and mass are estimates.",
        f"  Gimbal masses: {what} a token {_f(gimbal.token_mass)} kg (simulators refuse massless moving bodies).",
    ]


def _inertial_values_xml(mass: float, com: np.ndarray, i: np.ndarray, ind: str) -> list[str]:
    return [
        f"{ind}<inertial>",
        f'{ind}  <origin xyz="{_v(com)}" rpy="0 0 0"/>',
        f'{ind}  <mass value="{_f(mass)}"/>',
        f'{ind}  <inertia ixx="{_f(i[0, 0])}" ixy="{_f(i[0, 1])}" ixz="{_f(i[0, 2])}" '
        f'iyy="{_f(i[1, 1])}" iyz="{_f(i[1, 2])}" izz="{_f(i[2, 2])}"/>',
        f"{ind}</inertial>",
    ]


def gimbal_links_xml(frames: LinkFrames, gimbal, prims: dict[str, list[Primitive]], mass: float | None,
                     prefix: str = "") -> list[str]:
    """The <link> elements of the gimbal: yaw_link, pitch_link, stylus (inertials of :func:`gimbal_inertials`,
    the primitives of phantom_description.geometry.gimbal_link_primitives) and the massless stylus_frame."""
    from .gimbal import GIMBAL_LINKS, STYLUS_FRAME

    poses = gimbal_frames_zero(frames, gimbal).in_dynamics
    inertials = gimbal_inertials(gimbal, mass)
    out = []
    for link in (*GIMBAL_LINKS, STYLUS_FRAME):
        out.append(f'  <link name="{prefix}{link}">')
        out += _inertial_values_xml(*inertials[link], "    ") if link in inertials else _massless_inertial_xml("    ")
        for p in prims.get(link, []):
            out += _shape_xml(p, poses[link], "    ", prefix)
        out.append("  </link>")
    return out


def gimbal_joints_xml(frames: LinkFrames, gimbal, prefix: str = "") -> list[str]:
    """The <joint> elements of the gimbal: yaw_joint (on the forearm), pitch_joint, roll_joint (passive: effort
    0, ranges and velocity bound of the data file, axes in {t}) and the fixed stylus_frame_joint."""
    from .gimbal import GIMBAL_JOINTS, GIMBAL_LINKS, STYLUS_FRAME

    origins = gimbal_frames_zero(frames, gimbal).origins
    parents = ("forearm", *GIMBAL_LINKS[:2])
    out = []
    for joint, parent, child, axis, (lo, hi) in zip(GIMBAL_JOINTS, parents, GIMBAL_LINKS, gimbal.axes, gimbal.ranges):
        out += [f'  <joint name="{prefix}{joint}" type="revolute">', f'    <parent link="{prefix}{parent}"/>',
                f'    <child link="{prefix}{child}"/>', f"    {_origin(origins[joint])}",
                f'    <axis xyz="{_v(axis)}"/>',
                f'    <limit lower="{_f(lo)}" upper="{_f(hi)}" effort="0" velocity="{_f(gimbal.velocity)}"/>',
                "  </joint>"]
    out += [f'  <joint name="{prefix}stylus_frame_joint" type="fixed">', f'    <parent link="{prefix}stylus"/>',
            f'    <child link="{prefix}{STYLUS_FRAME}"/>', f"    {_origin(origins['stylus_frame_joint'])}", "  </joint>"]
    return out


def packaged_urdf_path(name: str = URDF_NAME) -> Path | None:
    """The URDF ``name`` (default the arm's; paths.GIMBAL_URDF_NAME the variant's) shipped inside an installed
    wheel, if this is one."""
    p = Path(str(resources.files("phantom_description"))) / "share" / "urdf" / name
    return p if p.is_file() else None

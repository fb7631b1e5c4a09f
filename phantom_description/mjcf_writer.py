"""Generate the Premium 1.5's native MJCF (the arm alone) and its scene from the data file.

The same model as the URDF (urdf_writer): the same bodies, inertials, joint names and joint coordinates
q = (theta1, theta2, theta3 - theta2) (docs/conventions.md), so q means the same in both, plus what the URDF
cannot say (docs/mjcf.md has the derivation and the measurements behind every setting):

- the parallelogram: two joint equalities (rear_link_joint = elbow_joint, parallel_link_joint =
  -elbow_joint) with a stiff ``solref`` (EQUALITY_SOLREF);
- stops at the data file's limits: joint ranges on q1, q2 and q3 (the parallelogram range), and theta3's
  range on the fixed tendon ``theta3`` = q2 + q3 (the mimic joints carry no range of their own: it would
  duplicate the elbow's stop);
- three motors driving theta1, theta2, theta3 as the real ones do (``motor3`` acts on the tendon theta3);
  ``ctrl`` is the joint-side torque tau_theta [N m] (docs/conventions.md), ``ctrlrange`` the continuous motor
  torque times the capstan ratio;
- Table 2's Coulomb friction as ``frictionloss`` on turret_joint (theta1), shoulder_joint (theta2) and the
  tendon theta3; its viscous terms are negative and not representable (MuJoCo's damping must be >= 0). A data
  set whose viscous terms are all >= 0 (an identified device) gets them as ``damping`` on the same three;
- no armature by default (Table 2 as published, which lacks the rotors: docs/control.md); ``rotor_armature=True`` adds the
  motors' reflected inertia (rotor inertia times ratio squared) on theta1, theta2 and the theta3 tendon;
- sites spatial_frame and tool_frame (the URDF's massless frame links);
- every primitive twice, in MuJoCo Menagerie's default classes: a ``visual`` geom (group 2, no contact, with
  its material) and a ``collision`` geom (group 3) of the same shape (free of self-contact inside the limits,
  tests/test_collision.py);
- keyframes ``home`` (the middle of the joint ranges) and ``zero`` (q = 0, the paper's reset pose).

The files follow MuJoCo Menagerie's conventions (docs/mjcf.md, "MuJoCo Menagerie's standard"): no XML prolog,
the generated-file comment inside ``<mujoco>``, 2-space indentation, and every tag longer than 120 columns
wrapped as Menagerie's ``format_xml.py`` wraps it (:func:`format_tags`), so its ``--check`` leaves them unchanged.

The gimbal variant (``gimbal=True``, :func:`gimbal_bodies_xml`): the URDF's gimbal bodies nested in the forearm,
yaw_link -> pitch_link -> stylus on the passive joints yaw_joint, pitch_joint, roll_joint (axes and ranges of the
gimbal's data file, no friction: none is known), the site stylus_frame; their masses are the URDF's (by default the
data file's token mass, which MuJoCo needs: "mass and inertia of moving bodies must be larger than mjMINVAL").

Output is deterministic: rotations are exact axis permutations written as ``xyaxes`` of 0 and +-1, floats
with repr.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

import numpy as np

from . import __version__
from .actuation import load_actuation
from .base_parameters import friction_parameters
from .device_data import DeviceData, load_device_data
from .geometry import MATERIALS, link_primitives
from .urdf_writer import (
    LINK_BODY,
    ROBOT_NAME,
    _f,
    _v,
    arm_parts,
    gimbal_frames_zero,
    gimbal_header_lines,
    gimbal_inertials,
    link_frames_zero,
    link_inertial,
    primitive_pose,
)

__all__ = ["MJCF_NAME", "SCENE_NAME", "TIMESTEP", "INTEGRATOR", "EQUALITY_SOLREF", "EQUALITY_SOLIMP", "LIMIT_SOLREF",
           "FRICTION_SOLREF", "MAX_WIDTH", "generate_mjcf", "generate_scene", "floor_height", "format_tags", "home_theta",
           "gimbal_bodies_xml"]

from .paths import GIMBAL_MJCF_NAME, MJCF_NAME  # noqa: E402

SCENE_NAME = "scene.xml"
#: Simulation settings (docs/mjcf.md: measured against Pinocchio).
TIMESTEP = 0.001
INTEGRATOR = "implicitfast"
#: Parallelogram equalities: time constant 2 timesteps (MuJoCo's stable minimum), critically damped
#: (MuJoCo's default 0.02 s lets the loop open by 5.6e-3 rad in the 0.3 s release; this, 1.1e-5).
EQUALITY_SOLREF = (0.002, 1.0)
#: ... and an impedance of 0.99-0.999 instead of MuJoCo's default 0.9-0.95: the constraint's softness
#: (1 - d) / d is 5-50 times smaller, so torques the stops push back against no longer open the loop (random
#: full-range torques: 2.7e-3 rad with the default, 7.0e-4 with this; 0.999-0.9999 gave 7.8e-5 with Newton but
#: 1.3e-3 with the CG solver, a sign of ill-conditioning: docs/mjcf.md).
EQUALITY_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)
#: Stops (joint ranges and the theta3 tendon range): 0.002 s, two timesteps. The default 0.02 s lets the 10 s
#: fall overshoot the stops by 0.041 rad, 0.005 s by 0.010 rad, this by 0.004 rad; under random full-range
#: torques theta3's stop is overrun by at most 0.030 rad at 0.005 s and 0.013 rad at 0.002 s (docs/mjcf.md).
LIMIT_SOLREF = (0.002, 1.0)
#: Coulomb friction (frictionloss) is a soft constraint in MuJoCo: where it should hold the arm it creeps;
#: 0.002 s instead of the default 0.02 s cuts the creep from theta0 tenfold (docs/mjcf.md).
FRICTION_SOLREF = (0.002, 1.0)

#: Menagerie's format_xml.py wraps a tag whose one-line form is longer than this many columns.
MAX_WIDTH = 120
#: Menagerie's default classes for geoms: what is drawn (group 2, no contact) and what collides (group 3,
#: hidden in MuJoCo's viewer by default).
VISUAL_CLASS, COLLISION_CLASS = "visual", "collision"

#: Body tree of the URDF (parent -> children), the joint each body hangs on, and the frame sites.
_TREE = {"base_link": ["turret"], "turret": ["upper_arm"], "upper_arm": ["forearm", "rear_link"],
         "forearm": [], "rear_link": ["parallel_link"], "parallel_link": []}
_JOINT = {"turret": "turret_joint", "upper_arm": "shoulder_joint", "forearm": "elbow_joint",
          "rear_link": "rear_link_joint", "parallel_link": "parallel_link_joint"}
_SITES = {"base_link": ("spatial_frame", "spatial_frame_joint"), "forearm": ("tool_frame", "tool_frame_joint")}


def _placement(T: np.ndarray) -> str:
    """pos and, unless identity, xyaxes of an exact transform (entries of R are 0 or +-1)."""
    p = np.round(T[:3, 3], 15) + 0.0
    R = np.round(T[:3, :3], 12) + 0.0
    out = f'pos="{_v(p)}"' if np.any(p) else ""
    if not np.array_equal(R, np.eye(3)):
        if not np.all(np.isin(R, (-1.0, 0.0, 1.0))):
            raise ValueError("MJCF writer needs axis-permutation rotations")
        out += f' xyaxes="{_v(np.concatenate([R[:, 0], R[:, 1]]))}"'
    return out.strip()


def _geom(p, T_D_link: np.ndarray, cls: str) -> str:
    """A primitive as a geom of class ``cls`` (visual: named ``<name>_visual``, with its material; collision:
    named as the URDF's <collision>); sizes and positions rounded to 1e-12 m (presentation geometry)."""
    T = primitive_pose(p, T_D_link)
    T[:3, 3] = np.round(T[:3, 3], 12)
    place = _placement(T)
    half = np.round(np.asarray(p.size, dtype=float) / 2, 12) + 0.0
    if p.kind == "box":
        size = _v(half)
    elif p.kind == "cylinder":
        size = _v((p.size[0], half[1]))
    else:
        size = _f(p.size[0])
    if cls == VISUAL_CLASS:
        return (f'<geom name="{p.name}_visual" class="{cls}" type="{p.kind}" size="{size}" {place} '
                f'material="{p.material}"/>').replace("  ", " ")
    return f'<geom name="{p.name}" class="{cls}" type="{p.kind}" size="{size}" {place}/>'.replace(" /", "/").replace("  ", " ")


def _geoms(prims, T_D_link: np.ndarray) -> list[str]:
    """A body's geoms, Menagerie's way: every primitive's visual geom, then every primitive's collision geom."""
    return [_geom(p, T_D_link, cls) for cls in (VISUAL_CLASS, COLLISION_CLASS) for p in prims]


_TAG = re.compile(r"^( *)<([\w:.-]+)((?: [\w:.-]+=\"[^\"]*\")*)(/?>)$")
_ATTR = re.compile(r'([\w:.-]+)="([^"]*)"')


def format_tags(lines: list[str], width: int = MAX_WIDTH) -> list[str]:
    """Wrap every opening tag longer than ``width`` columns as MuJoCo Menagerie's format_xml.py does: the
    first line filled greedily with attributes, the rest on continuation lines indented one level deeper
    (2 more spaces), each filled greedily; the last line keeps room for ``>`` or ``/>``. Other lines
    (comments, closing tags, blank lines) are left as they are."""
    out = []
    for line in lines:
        m = _TAG.match(line)
        if len(line) <= width or m is None:
            out.append(line)
            continue
        ind, tag, attrs, end = m.groups()
        items = [f'{k}="{v}"' for k, v in _ATTR.findall(attrs)]
        current = f"{ind}<{tag}"
        for i, a in enumerate(items):
            limit = width - (len(end) if i == len(items) - 1 else 0)
            if len(f"{current} {a}") <= limit:
                current = f"{current} {a}"
            else:
                out.append(current)
                current = f"{ind}  {a}"
        out.append(current + end)
    return out


def _carries_viscous(data: DeviceData) -> bool:
    """Whether the viscous friction pi16..pi18 is written as ``damping``: only if it dissipates (all >= 0; MuJoCo's
    damping must be non-negative). Table 2's is negative; an identified device's usually is not."""
    return bool(np.all(data.pi_table2[15:18] >= 0.0))


def _header(data: DeviceData, what: str) -> list[str]:
    """The generated-file comment, the first child of <mujoco> (Menagerie's formatter drops anything before the
    root element: an XML prolog, a comment)."""
    digest = hashlib.sha256(Path(data.path).read_bytes()).hexdigest() if data.path else "unknown"
    return [
        "  <!--",
        f"    GENERATED FILE, do not edit. {what}, written by phantom_description.mjcf_writer",
        f"    (phantom-premium {__version__}) with `phantom-description generate`, from the data file",
        "    phantom_description/data/premium_1_5.toml",
        f"    (sha256 {digest}).",
        "    The URDF's bodies, inertials, joints and q = (theta1, theta2, theta3 - theta2); the parallelogram closed",
        "    by stiff joint equalities; stops at the data file's limits (theta3 on the tendon theta3 = q2 + q3);",
        "    motors on theta1, theta2, theta3 (ctrl = joint-side torque [N m]); Table 2's Coulomb friction as",
        ("    frictionloss and its viscous friction as damping. Derivation: docs/mjcf.md." if _carries_viscous(data) else
         "    frictionloss (its negative viscous terms are not representable). Derivation: docs/mjcf.md."),
        "  -->",
    ]


def _defaults() -> list[str]:
    """The <default> block: the robot's class (joint axis, stops, friction and equality settings, sites) and,
    inside it, Menagerie's ``visual`` and ``collision`` geom classes."""
    return [
        "  <default>",
        f'    <default class="{ROBOT_NAME}">',
        f'      <joint axis="0 0 1" solreflimit="{_v(LIMIT_SOLREF)}" solreffriction="{_v(FRICTION_SOLREF)}"/>',
        f'      <tendon solreflimit="{_v(LIMIT_SOLREF)}" solreffriction="{_v(FRICTION_SOLREF)}"/>',
        f'      <equality solref="{_v(EQUALITY_SOLREF)}" solimp="{_v(EQUALITY_SOLIMP)}"/>',
        '      <site size="0.004" group="4" rgba="1 0.5 0 1"/>',
        f'      <default class="{VISUAL_CLASS}">',
        '        <geom group="2" contype="0" conaffinity="0"/>',
        "      </default>",
        f'      <default class="{COLLISION_CLASS}">',
        '        <geom group="3"/>',
        "      </default>",
        "    </default>",
        "  </default>",
    ]


def home_theta(data: DeviceData | None = None) -> np.ndarray:
    """The ``home`` keyframe's pose [rad]: the middle of each theta range (data file), checked inside the
    parallelogram's limits; the tool is then in the middle of the workspace, in front of and above the base."""
    from .limits import within_limits

    data = data or load_device_data()
    theta = data.theta_limits.mean(axis=1)
    if not within_limits(theta[None, :], data.theta_limits, data.parallelogram_limits)[0]:
        raise ValueError(f"the middle of the theta ranges {theta} rad is outside the parallelogram's limits")
    return theta


def _keyframes(data: DeviceData, gimbal: bool = False) -> list[str]:
    """Keyframes ``home`` (Menagerie's name for a model's rest pose: the middle of the ranges) and ``zero``
    (q = 0: upper arm horizontal, forearm vertical, the encoders' reset pose); qpos in the MJCF's joint order,
    the mimic joints on the loop (rear = elbow, parallel = -elbow); the gimbal variant's three gimbal joints at
    zero in both (its bodies nest in the forearm's, so their joints come after elbow_joint, before the mimic ones)."""
    from .kinematics import theta_to_q

    q = theta_to_q(home_theta(data))
    gimbal_zero = [0.0, 0.0, 0.0] if gimbal else []
    home = np.array([q[0], q[1], q[2], *gimbal_zero, q[2], -q[2]]) + 0.0
    return [
        "  <keyframe>",
        f'    <key name="home" qpos="{_v(home)}"/>',
        f'    <key name="zero" qpos="{" ".join(["0"] * (8 if gimbal else 5))}"/>',
        "  </keyframe>",
    ]


def gimbal_bodies_xml(frames, gimbal, prims, mass: float | None, ind: str) -> list[str]:
    """The gimbal's bodies for the forearm's body (indent ``ind``): yaw_link, pitch_link, stylus nested, each with
    its inertial (urdf_writer.gimbal_inertials), passive joint (axis, range), geoms, and the site stylus_frame."""
    from .gimbal import GIMBAL_JOINTS, GIMBAL_LINKS, STYLUS_FRAME

    g = gimbal_frames_zero(frames, gimbal)
    inertials = gimbal_inertials(gimbal, mass)
    out: list[str] = []
    for k, (link, joint, axis, (lo, hi)) in enumerate(zip(GIMBAL_LINKS, GIMBAL_JOINTS, gimbal.axes, gimbal.ranges)):
        pad = ind + "  " * k
        place = _placement(g.origins[joint])
        out.append(f'{pad}<body name="{link}" {place}>'.replace(" >", ">"))
        m, com, I = inertials[link]
        full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
        out.append(f'{pad}  <inertial pos="{_v(com)}" mass="{_f(m)}" fullinertia="{_v(full)}"/>')
        out.append(f'{pad}  <joint name="{joint}" axis="{_v(axis)}" range="{_f(lo)} {_f(hi)}"/>')
        out += [f"{pad}  {line}" for line in _geoms(prims.get(link, []), g.in_dynamics[link])]
    pad = ind + "  " * (len(GIMBAL_LINKS) - 1)
    out.append(f'{pad}  <site name="{STYLUS_FRAME}" {_placement(g.origins["stylus_frame_joint"])}/>'.replace(" />", "/>"))
    for k in reversed(range(len(GIMBAL_LINKS))):
        out.append(f"{ind + '  ' * k}</body>")
    return out


def generate_mjcf(data: DeviceData | None = None, length_set: str = "default", *,
                  rotor_armature: bool = False, gimbal: bool = False, gimbal_mass: float | None = None,
                  gimbal_data=None) -> str:
    """The MJCF text (deterministic) of the arm alone; ``rotor_armature=True`` adds the rotors' reflected
    inertia (off by default: the model stands for Table 2 as published, which does not contain it; docs/control.md).
    ``gimbal=True``: the gimbal variant (module docstring), ``gimbal_mass`` and ``gimbal_data`` as
    urdf_writer.generate_urdf's."""
    data = data or load_device_data()
    L, frames, bodies, prims, limits, gdata, gimbal_mass = arm_parts(data, length_set, gimbal, gimbal_mass,
                                                                     gimbal_data)
    lim = data.theta_limits
    act = load_actuation(data)
    effort = act.continuous_torque  # ratio x nominal motor torque, on theta
    coulomb, _ = friction_parameters(data.pi_table2)  # Table 2's pi13..pi15 (eq. 14)
    armature = act.reflected_rotor_inertia if rotor_armature else np.zeros(3)  # ratio^2 x rotor inertia

    viscous = data.pi_table2[15:18]
    damp = _carries_viscous(data)

    def arm(i: int) -> str:
        out = f' damping="{_f(viscous[i])}"' if damp else ""
        return out + (f' armature="{_f(armature[i])}"' if rotor_armature else "")

    joint_extra = {
        "turret_joint": f' frictionloss="{_f(coulomb[0])}"{arm(0)}',
        "shoulder_joint": f' frictionloss="{_f(coulomb[1])}"{arm(1)}',
    }
    header = _header(data, "MJCF of the arm alone" if not gimbal else "MJCF of the arm with its stylus gimbal")
    if gimbal:
        header[-1:-1] = ["  " + line for line in gimbal_header_lines(gdata, gimbal_mass)]
    out = [f'<mujoco model="{ROBOT_NAME}">'] + header + [
        "",
        '  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>',
        "",
        f'  <option timestep="{_f(TIMESTEP)}" integrator="{INTEGRATOR}"/>',
        "",
    ] + _defaults() + [
        "",
        "  <asset>",
    ]
    for name, rgba in MATERIALS.items():
        out.append(f'    <material name="{name}" rgba="{_v(rgba)}"/>')
    out += ["  </asset>", "", "  <worldbody>"]

    def body(name: str, ind: str, T: np.ndarray | None) -> None:
        cls = f' childclass="{ROBOT_NAME}"' if name == "base_link" else ""
        place = "" if T is None else " " + _placement(T)
        out.append(f'{ind}<body name="{name}"{place}{cls}>'.replace(" >", ">"))
        T_D = frames.in_dynamics[name]
        if name in LINK_BODY:
            b = bodies[LINK_BODY[name]]
            com, I = link_inertial(b, name, T_D, L)
            full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
            out.append(f'{ind}  <inertial pos="{_v(com)}" mass="{_f(b.mass)}" fullinertia="{_v(full)}"/>')
        else:  # the fixed base: explicitly massless, as in the URDF (Pinocchio's MJCF parser needs an inertial
            out.append(f'{ind}  <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>')  # on every body)
        if name in _JOINT:
            j = _JOINT[name]
            if j in limits:
                rng = f' range="{_f(limits[j]["lower"])} {_f(limits[j]["upper"])}"'
            else:  # the mimic joints follow the elbow: a second, identical stop would only duplicate its
                rng = ""  # constraint (the URDF must give every revolute joint a range; MJCF need not)
            out.append(f'{ind}  <joint name="{j}"{rng}{joint_extra.get(j, "")}/>')
        out.extend(f"{ind}  {g}" for g in _geoms(prims.get(name, []), T_D))
        if name in _SITES:
            site, joint = _SITES[name]
            out.append(f'{ind}  <site name="{site}" {_placement(frames.origins[joint])}/>')
        if gimbal and name == "forearm":
            out.extend(gimbal_bodies_xml(frames, gdata, prims, gimbal_mass, ind + "  "))
        for child in _TREE[name]:
            body(child, ind + "  ", frames.origins[_JOINT[child]])
        out.append(f"{ind}</body>")

    body("base_link", "    ", None)
    th3 = lim[2]
    out += [
        "  </worldbody>",
        "",
        "  <contact>",
        '    <exclude body1="base_link" body2="turret"/>',
        "  </contact>",
        "",
        "  <equality>",
        f'    <joint joint1="rear_link_joint" joint2="elbow_joint" polycoef="0 1 0 0 0" class="{ROBOT_NAME}"/>',
        f'    <joint joint1="parallel_link_joint" joint2="elbow_joint" polycoef="0 -1 0 0 0" class="{ROBOT_NAME}"/>',
        "  </equality>",
        "",
        "  <tendon>",
        f'    <fixed name="theta3" class="{ROBOT_NAME}" range="{_f(th3[0])} {_f(th3[1])}" frictionloss="{_f(coulomb[2])}"{arm(2)}>',
        '      <joint joint="shoulder_joint" coef="1"/>',
        '      <joint joint="elbow_joint" coef="1"/>',
        "    </fixed>",
        "  </tendon>",
        "",
        "  <actuator>",
        f'    <motor name="motor1" joint="turret_joint" ctrlrange="{_f(-effort[0])} {_f(effort[0])}"/>',
        f'    <motor name="motor2" joint="shoulder_joint" ctrlrange="{_f(-effort[1])} {_f(effort[1])}"/>',
        f'    <motor name="motor3" tendon="theta3" ctrlrange="{_f(-effort[2])} {_f(effort[2])}"/>',
        "  </actuator>",
        "",
    ] + _keyframes(data, gimbal) + [
        "</mujoco>",
    ]
    return "\n".join(format_tags(out)) + "\n"


def floor_height(data: DeviceData | None = None) -> float:
    """Height [m] of the scene's floor in base_link: 1 cm below the lowest point any geom reaches inside the
    limits (the tool reaches below the base plate's plane), rounded down to the centimetre."""
    from .kinematics import theta_to_q
    from .workspace import sample_theta

    data = data or load_device_data()
    L = data.lengths()
    frames = link_frames_zero(data)
    prims = link_primitives(L, data.shoulder_height)
    lim, par = data.theta_limits, data.parallelogram_limits
    grid = np.stack(np.meshgrid(*[np.linspace(lo, hi, 11) for lo, hi in lim], indexing="ij"), -1).reshape(-1, 3)
    states = np.vstack([grid, sample_theta(lim, par, 500, np.random.default_rng(0))])
    from .limits import within_limits

    states = states[within_limits(states, lim, par)]
    lowest = np.inf
    for q in theta_to_q(states):
        T = _link_poses(frames, q)
        for link, ps in prims.items():
            for p in ps:
                P = T[link] @ primitive_pose(p, frames.in_dynamics[link])
                lowest = min(lowest, _lowest_z(p, P))
    return float(np.floor((lowest - 0.01) * 100.0) / 100.0)


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def _link_poses(frames, q) -> dict[str, np.ndarray]:
    o = frames.origins
    T = {"base_link": np.eye(4)}
    T["turret"] = o["turret_joint"] @ _rz(q[0])
    T["upper_arm"] = T["turret"] @ o["shoulder_joint"] @ _rz(q[1])
    T["forearm"] = T["upper_arm"] @ o["elbow_joint"] @ _rz(q[2])
    T["rear_link"] = T["upper_arm"] @ o["rear_link_joint"] @ _rz(q[2])
    T["parallel_link"] = T["rear_link"] @ o["parallel_link_joint"] @ _rz(-q[2])
    return T


def _lowest_z(p, P: np.ndarray) -> float:
    z = P[2, 3]
    if p.kind == "sphere":
        return z - p.size[0]
    if p.kind == "box":
        return z - 0.5 * float(np.abs(P[2, :3]) @ np.asarray(p.size))
    r, length = p.size
    a = abs(P[2, 2])  # cylinder axis = local z
    return z - 0.5 * length * a - r * np.sqrt(max(0.0, 1.0 - a * a))


def generate_scene(data: DeviceData | None = None, gimbal: bool = False) -> str:
    """scene.xml: includes the arm's MJCF and adds a floor below every in-limit pose, a stand under the base
    plate (its footprint) from the floor up, and a light. ``gimbal=True``: scene_gimbal.xml, the same scene
    around the gimbal variant's MJCF (the floor is the arm's: the stylus, turned down, can reach it, as a real
    stylus reaches the table)."""
    data = data or load_device_data()
    z = floor_height(data)
    prims = {p.name: p for p in link_primitives(data.lengths(), data.shoulder_height)["base_link"]}
    frames = link_frames_zero(data)
    plate = primitive_pose(prims["base_plate"], frames.in_dynamics["base_link"])
    size = np.abs(plate[:3, :3]) @ np.asarray(prims["base_plate"].size)  # extents in base_link
    bottom = plate[2, 3] - size[2] / 2
    stand = (size[0] / 2, size[1] / 2, (bottom - z) / 2)
    centre = (plate[0, 3], plate[1, 3], (bottom + z) / 2)
    what = "Scene of the arm with its stylus gimbal" if gimbal else "Scene of the arm"
    return "\n".join(format_tags([f'<mujoco model="{ROBOT_NAME} scene">'] + _header(data, what) + [
        "",
        f'  <include file="{GIMBAL_MJCF_NAME if gimbal else MJCF_NAME}"/>',
        "",
        '  <statistic center="0.1 0 0.1" extent="0.5"/>',
        "",
        "  <visual>",
        '    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>',
        '    <global azimuth="150" elevation="-20"/>',
        "  </visual>",
        "",
        "  <asset>",
        '    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>',
        '    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" '
        'markrgb="0.8 0.8 0.8" width="300" height="300"/>',
        '    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>',
        '    <material name="stand" rgba="0.45 0.35 0.25 1"/>',
        "  </asset>",
        "",
        "  <worldbody>",
        '    <light pos="0 0 1.5" dir="0 0 -1" directional="true"/>',
        f'    <geom name="floor" pos="0 0 {_f(z)}" size="0 0 0.05" type="plane" material="groundplane"/>',
        f'    <geom name="stand" type="box" pos="{_v(np.round(centre, 15) + 0.0)}" size="{_v(np.round(stand, 15) + 0.0)}" '
        'material="stand"/>',
        "  </worldbody>",
        "</mujoco>",
    ])) + "\n"

"""The project's speed goals (issue 14), each measured against a baseline in the same process.

    python -m benchmarks            full run (1e6 states for the batches; a few minutes)
    python -m benchmarks --quick    smoke run (small sizes, one repeat; what CI runs; times meaningless)
    python -m benchmarks --only per-call,batch,start-up,haptic-step,plant,teleoperation   a subset of the groups

Per item it prints the project's time, the baseline's time (same process, or fresh processes for the start-up
items), the ratio project / baseline and the goal on that ratio. Every time is the minimum over interleaved
repeats (item A, item B, item A, ...), so that a machine shared with other work slows both sides alike and
the minimum keeps the undisturbed run. Nothing here asserts anything: see docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

__all__ = ["Item", "main"]


@dataclass
class Item:
    group: str
    name: str
    project: float  # seconds (per call, per state, or per process)
    baseline: float
    goal: float  # project / baseline must be <= goal
    unit: str  # 'us/call', 'us/sample', 'ns/state', 'ms'
    baseline_name: str

    @property
    def ratio(self) -> float:
        return self.project / self.baseline

    @property
    def met(self) -> bool:
        return self.ratio <= self.goal


def interleaved_min(fns: dict[str, Callable[[], object]], number: int, repeats: int) -> dict[str, float]:
    """Seconds per call of each fn: min over ``repeats`` rounds, each timing ``number`` calls of every fn in turn."""
    best = {k: float("inf") for k in fns}
    for fn in fns.values():  # first calls apart (the compiled faces are installed on the first call)
        fn()
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            best[k] = min(best[k], (time.perf_counter() - t0) / number)
    return best


# -- per call --------------------------------------------------------------------------------------------------


def per_call(quick: bool) -> list[Item]:
    """Each face against the bare Pinocchio call(s) computing the same quantity (q precomputed)."""
    import pinocchio as pin

    from phantom_pin.model import load

    model = load()
    f = model.fast
    m, d = model.pin_model, model.pin_data
    th, dth, ddth = np.array([0.1, 0.2, 0.15]), np.array([0.5, -1.0, 2.0]), np.array([3.0, -2.0, 1.0])
    tau = f.inverse_dynamics(th, dth, ddth, True)
    q, v, a = f.to_q(th), f.to_q(dth), f.to_q(ddth)
    mf, df = model.full_model, model.full_model.createData()
    GT = model.G @ model.T
    qf, vf = GT @ th + model.c, GT @ dth
    tool = m.getFrameId("tool_frame")

    def bare_fk():
        pin.forwardKinematics(m, d, q)
        return pin.updateFramePlacement(m, d, tool)

    def bare_fd():
        pin.crba(m, d, q)
        return pin.nonLinearEffects(m, d, q, v)

    cases = [  # name, bare call (name), bare, fast, checked
        ("forward_kinematics", "forwardKinematics + updateFramePlacement", bare_fk,
         lambda: f.forward_kinematics(th), lambda: model.forward_kinematics(th)),
        ("jacobian (spatial)", "computeFrameJacobian", lambda: pin.computeFrameJacobian(m, d, q, tool, pin.WORLD),
         lambda: f.jacobian(th, "spatial"), lambda: model.jacobian(th, "spatial")),
        ("jacobian (body)", "computeFrameJacobian", lambda: pin.computeFrameJacobian(m, d, q, tool, pin.LOCAL),
         lambda: f.jacobian(th, "body"), lambda: model.jacobian(th, "body")),
        ("mass_matrix", "crba", lambda: pin.crba(m, d, q), lambda: f.mass_matrix(th), lambda: model.mass_matrix(th)),
        ("gravity", "computeGeneralizedGravity", lambda: pin.computeGeneralizedGravity(m, d, q),
         lambda: f.gravity(th), lambda: model.gravity(th)),
        ("inverse_dynamics (no friction)", "rnea", lambda: pin.rnea(m, d, q, v, a),
         lambda: f.inverse_dynamics(th, dth, ddth, False), lambda: model.inverse_dynamics(th, dth, ddth, False)),
        ("inverse_dynamics (friction)", "rnea", lambda: pin.rnea(m, d, q, v, a),
         lambda: f.inverse_dynamics(th, dth, ddth, True), lambda: model.inverse_dynamics(th, dth, ddth, True)),
        ("forward_dynamics (friction)", "crba + nonLinearEffects", bare_fd,
         lambda: f.forward_dynamics(th, dth, tau, True), lambda: model.forward_dynamics(th, dth, tau, True)),
        ("coriolis_matrix", "computeCoriolisMatrix (5-joint tree)", lambda: pin.computeCoriolisMatrix(mf, df, qf, vf),
         lambda: f.coriolis_matrix(th, dth), lambda: model.coriolis_matrix(th, dth)),
    ]
    fns = {}
    for name, _, bare, fast, checked in cases:
        fns[(name, "bare")], fns[(name, "fast")], fns[(name, "checked")] = bare, fast, checked
    t = interleaved_min(fns, number=200 if quick else 3000, repeats=1 if quick else 15)
    items = []
    for name, bare_name, *_ in cases:
        b = t[(name, "bare")]
        items.append(Item("per call", f"{name}: .fast", t[(name, "fast")], b, 1.5, "us/call", bare_name))
        items.append(Item("per call", f"{name}: checked", t[(name, "checked")], b, 3.0, "us/call", bare_name))
    return items


# -- batch -----------------------------------------------------------------------------------------------------


def batch(quick: bool) -> list[Item]:
    """N states: the model's batch methods against pin.rneaInParallel on one thread; the regressor against
    writing its 54 doubles per state into a preallocated array."""
    import pinocchio as pin

    from phantom_description.workspace import sample_theta
    from phantom_pin.fast import kernels
    from phantom_pin.model import load

    model = load()
    n = 10_000 if quick else 1_000_000
    rng = np.random.default_rng(0)
    th = sample_theta(model.theta_limits, model.parallelogram_limits, n, rng)
    dth, ddth = rng.uniform(-5, 5, (n, 3)), rng.uniform(-50, 50, (n, 3))
    T = np.array(model.T)
    Q, V, A = (np.asfortranarray((x @ T.T).T) for x in (th, dth, ddth))
    pool = pin.ModelPool(model.pin_model, 1)
    out3, out33, outY = np.empty((n, 3)), np.empty((n, 3, 3)), np.empty((n, 3, 18))
    for nt in (1, 2):  # compile (or load from the cache) and start the threads outside the timing
        model.inverse_dynamics_batch(th, dth, ddth, num_threads=nt)
        model.mass_matrix_batch(th, num_threads=nt)
        model.gravity_batch(th, num_threads=nt)
        kernels.regressor(th, dth, ddth, num_threads=nt)
    fns = {
        "rnea": lambda: pin.rneaInParallel(1, pool, Q, V, A),
        "id1": lambda: model.inverse_dynamics_batch(th, dth, ddth, out=out3),
        "id2": lambda: model.inverse_dynamics_batch(th, dth, ddth, num_threads=2, out=out3),
        "idnp": lambda: kernels._numpy_inverse_dynamics(th, dth, ddth, model.base_parameters, 1, 0.05, out3),
        "mm1": lambda: model.mass_matrix_batch(th, out=out33),
        "mm2": lambda: model.mass_matrix_batch(th, num_threads=2, out=out33),
        "g1": lambda: model.gravity_batch(th, out=out3),
        "g2": lambda: model.gravity_batch(th, num_threads=2, out=out3),
        "fill": lambda: outY.fill(1.0),
        "reg1": lambda: kernels.regressor(th, dth, ddth, out=outY),
        "reg2": lambda: kernels.regressor(th, dth, ddth, num_threads=2, out=outY),
    }
    t = {k: v / n for k, v in interleaved_min(fns, number=1, repeats=1 if quick else 7).items()}
    rnea = "pin.rneaInParallel, 1 thread"
    backend = kernels.backend()
    return [
        Item("batch", f"inverse_dynamics_batch, 1 thread ({backend})", t["id1"], t["rnea"], 1 / 25, "ns/state", rnea),
        Item("batch", f"inverse_dynamics_batch, 2 threads ({backend})", t["id2"], t["rnea"], 1 / 40, "ns/state", rnea),
        Item("batch", "numpy closed form (the fallback, for reference)", t["idnp"], t["rnea"], float("inf"), "ns/state",
             rnea),
        Item("batch", f"mass_matrix_batch, 1 thread ({backend})", t["mm1"], t["rnea"], 1 / 25, "ns/state", rnea),
        Item("batch", f"mass_matrix_batch, 2 threads ({backend})", t["mm2"], t["rnea"], 1 / 40, "ns/state", rnea),
        Item("batch", f"gravity_batch, 1 thread ({backend})", t["g1"], t["rnea"], 1 / 25, "ns/state", rnea),
        Item("batch", f"gravity_batch, 2 threads ({backend})", t["g2"], t["rnea"], 1 / 40, "ns/state", rnea),
        Item("batch", f"kernels.regressor (N, 3, 18), 1 thread ({backend})", t["reg1"], t["fill"], 2.0, "ns/state",
             "out.fill: writing 54 doubles"),
        Item("batch", f"kernels.regressor (N, 3, 18), 2 threads ({backend})", t["reg2"], t["fill"], 2.0, "ns/state",
             "out.fill: writing 54 doubles"),
    ]


# -- start-up and the main job (fresh processes) -----------------------------------------------------------------

_TIMED = "import time as _t; _t0 = _t.perf_counter(); {code}; print(_t.perf_counter() - _t0)"


def _fresh(code: str) -> float:
    """Seconds of ``code`` in a fresh interpreter (its own clock: interpreter start-up excluded)."""
    out = subprocess.run([sys.executable, "-c", _TIMED.format(code=code)], capture_output=True, text=True,
                         check=True, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    return float(out.stdout.strip().splitlines()[-1])


def _show_imports(html: str) -> list[str]:
    """The modules a first ``show`` export imports (in import order), found in a fresh process."""
    code = (
        "import sys, io, contextlib\n"
        "import phantom_pin.cli, phantom_pin.viz\n"
        "before = set(sys.modules)\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    phantom_pin.viz.show({html!r})\n"
        "print(' '.join(m for m in sys.modules if m not in before and sys.modules[m] is not None))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONWARNINGS": "ignore"})
    return out.stdout.split()


def _fresh_show(html: str, modules: list[str]) -> tuple[float, float, float]:
    """(imports the export needs, first export after them, repeated export) in one fresh process, seconds."""
    code = (
        "import time, io, contextlib, importlib\n"
        "t0 = time.perf_counter()\n"
        "import phantom_pin.cli, phantom_pin.viz\n"
        f"for m in {modules!r}:\n"
        "    importlib.import_module(m)\n"
        "t1 = time.perf_counter()\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    phantom_pin.viz.show({html!r}); t2 = time.perf_counter(); phantom_pin.viz.show({html!r})\n"
        "    t3 = time.perf_counter()\n"
        "print(t1 - t0, t2 - t1, t3 - t2)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONWARNINGS": "ignore"})
    a, b, c = (float(x) for x in out.stdout.split())
    return a, b, c


def start_up(quick: bool) -> list[Item]:
    repeats = 1 if quick else 7
    load_t = pin_t = float("inf")
    imports = first = again = float("inf")
    with tempfile.TemporaryDirectory() as tmp:
        html = str(Path(tmp) / "page.html")
        modules = _show_imports(html)
        for _ in range(repeats):
            pin_t = min(pin_t, _fresh("import pinocchio"))
            load_t = min(load_t, _fresh("import phantom_pin; phantom_pin.load()"))
            a, b, c = _fresh_show(html, modules)
            imports, first, again = min(imports, a), min(first, b), min(again, c)
    return [
        Item("start-up", "import phantom_pin; phantom_pin.load()", load_t, pin_t, 1.3, "ms", "import pinocchio"),
        Item("start-up", "first show export, after the imports it needs", first, again, 1.5, "ms", "repeated export"),
        Item("start-up", "those imports (phantom_pin.cli and what show imports)", imports, again, float("inf"), "ms",
             "repeated export"),
    ]


# -- the full 1 kHz haptic step (issue 12) ---------------------------------------------------------------------


def haptic_step(quick: bool) -> list[Item]:
    """HapticLoop.step (encoder counts in, motor currents out: gravity compensation + a virtual wall, saturated)
    against the bare Pinocchio rnea call and against the 1 ms period of a 1 kHz loop (goal: the step fits it)."""
    import warnings

    import pinocchio as pin

    from phantom_description.errors import SaturationWarning
    from phantom_pin.control import VirtualWall
    from phantom_pin.device import Device
    from phantom_pin.haptic_loop import HapticLoop
    from phantom_pin.model import load

    model = load()
    f = model.fast
    dev = Device()
    th = np.array([0.1, 0.2, 0.15])
    counts = dev.theta_to_counts(th)
    p = f.forward_kinematics(th)[:3, 3]
    up = np.array([0.0, 1.0, 0.0])
    free = HapticLoop(model, VirtualWall(model, point=p - 0.01 * up, normal=up, stiffness=1000.0, damping=2.0))
    contact = HapticLoop(model, VirtualWall(model, point=p + 5e-4 * up, normal=up, stiffness=1000.0, damping=2.0))
    thermal = HapticLoop(model, VirtualWall(model, point=p + 5e-4 * up, normal=up, stiffness=1000.0, damping=2.0),
                         limit="thermal")
    gravity_only = HapticLoop(model, None)
    seq = counts + np.array([[k % 7, -(k % 5), k % 3] for k in range(64)])  # the velocity filter sees motion
    state = {"i": 0}

    def stepper(loop):
        def run():
            i = state["i"] = (state["i"] + 1) & 63
            return loop.step(seq[i])
        return run

    m, d, q, zero = model.pin_model, model.pin_data, f.to_q(th), np.zeros(3)
    fns = {
        "rnea": lambda: pin.rnea(m, d, q, zero, zero),
        "gravity": stepper(gravity_only),
        "free": stepper(free),
        "contact": stepper(contact),
        "thermal": stepper(thermal),
    }
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SaturationWarning)
        t = interleaved_min(fns, number=200 if quick else 3000, repeats=1 if quick else 15)
    rnea, period = "rnea", "the 1 ms period of a 1 kHz loop"
    items = []
    for key, name in (("gravity", "gravity compensation"), ("free", "gravity + wall, free space"),
                      ("contact", "gravity + wall, in contact")):
        items.append(Item("haptic step", f"HapticLoop.step, {name}", t[key], t["rnea"], float("inf"), "us/call", rnea))
        items.append(Item("haptic step", f"HapticLoop.step, {name}: share of 1 ms", t[key], 1e-3, 0.1, "us/call",
                          period))
    items.append(Item("haptic step", "HapticLoop.step, in contact, thermal limit (phantom_pin.thermal)", t["thermal"],
                      t["contact"], 1.3, "us/call", "the same step with the continuous limit"))
    return items


# -- the plant against MuJoCo (issue 24) ---------------------------------------------------------------------------


def plant(quick: bool) -> list[Item]:
    """The package's plant against MuJoCo stepping the committed MJCF, both on one thread, per simulated step.

    MuJoCo: mujoco.rollout of mjcf/phantom_premium_1_5.xml from its keyframe "home" with zero controls, the same
    number of steps at the MJCF's dt (1 ms). The package: simulate of 5 s at 1 ms, gravity compensation plus a
    wall (2 kN/m, 5 N s/m) pushed 2 mm into, smooth friction, the stops, the peak limit, RK4, zero-order hold
    (goal: >= 2x MuJoCo's steps per second, ratio <= 1/2); zwidth on a 20 x 20 grid counted as grid points x 1000
    steps (goal >= 5x MuJoCo's per thread, ratio <= 1/5). For reference (no goal): the same run with the controller
    at every RK4 stage, and on the Python path (one repeat: it is slow)."""
    import warnings

    import mujoco
    from mujoco import rollout

    import phantom_pin.stability as stab
    from phantom_pin.control import GravityCompensation, VirtualWall
    from phantom_pin.model import load
    from phantom_pin.simulation import simulate

    root = Path(__file__).resolve().parents[1]
    mj = mujoco.MjModel.from_xml_path(str(root / "mjcf" / "phantom_premium_1_5.xml"))
    data = mujoco.MjData(mj)
    mujoco.mj_resetDataKeyframe(mj, data, mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_KEY, "home"))
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(mj, spec))
    mujoco.mj_getState(mj, data, state0, spec)
    dt = float(mj.opt.timestep)
    duration = 0.5 if quick else 5.0
    steps = int(round(duration / dt))
    controls = np.zeros((1, steps, mj.nu))
    out_state = np.empty((1, steps, state0.size))

    model = load()
    th0 = np.array([0.0, 0.3, 0.15])
    up = np.array([0.0, 1.0, 0.0])
    wall = GravityCompensation(model) + VirtualWall(model, model.tool_point(th0) + 0.002 * up, up, 2000.0, 5.0)
    run = dict(tau=wall, friction="smooth", stops=True, motor_limit="peak", method="rk4")
    grid = 4 if quick else 20
    axis = stab.wall_axis(model, np.zeros(3), up)
    Ks, Bs = np.geomspace(500.0, 50e3, grid), np.linspace(0.0, 10.0, grid)
    warnings.simplefilter("ignore")
    fns = {
        "mujoco": lambda: rollout.rollout(mj, data, state0, controls, state=out_state),
        "zoh": lambda: simulate(model, th0, np.zeros(3), duration, dt, zero_order_hold=True, **run),
        "stages": lambda: simulate(model, th0, np.zeros(3), duration, dt, zero_order_hold=False, **run),
    }
    path = simulate(model, th0, np.zeros(3), dt, dt, zero_order_hold=True, **run).path
    t = {k: v / steps for k, v in interleaved_min(fns, number=1, repeats=1 if quick else 9).items()}
    z = interleaved_min({"mujoco": fns["mujoco"], "zwidth": lambda: stab.zwidth(model, np.zeros(3), axis.normal, Ks,
                                                                                   Bs)},
                        number=1, repeats=1 if quick else 5)
    z_step = z["zwidth"] / (grid * grid * int(round(stab.RUN_TIME / dt)))
    t0 = time.perf_counter()
    simulate(model, th0, np.zeros(3), duration, dt, zero_order_hold=True, engine="python", **run)
    python = (time.perf_counter() - t0) / steps
    base = "mujoco.rollout of the MJCF, 1 thread"
    return [
        Item("plant", f"simulate {duration:g} s, gravity + wall, RK4, zero-order hold ({path})", t["zoh"],
             t["mujoco"], 1 / 2, "us/step", base),
        Item("plant", f"the same, the controller at every RK4 stage ({path})", t["stages"], t["mujoco"],
             float("inf"), "us/step", base),
        Item("plant", f"zwidth {grid} x {grid}, per grid point x 1000 steps, 1 thread", z_step, z["mujoco"] / steps,
             1 / 5, "us/step", base),
        Item("plant", "simulate on the Python path (engine='python', the reference; 1 repeat)", python, t["mujoco"],
             float("inf"), "us/step", base),
    ]


# -- the teleoperation loop (issue 25): its cost by part -----------------------------------------------------------


class _PartTimer:
    """Wall time spent inside methods of the loop's parts, accumulated while installed (the methods are wrapped,
    then restored): each wrap costs two perf_counter calls per sample, below 1 % of a sample."""

    def __init__(self, targets: dict[str, tuple[type, str]]) -> None:
        self.targets, self.total, self._saved = targets, {k: 0.0 for k in targets}, {}

    def __enter__(self):
        for key, (cls, name) in self.targets.items():
            original = getattr(cls, name)
            self._saved[key] = (cls, name, original)

            def timed(*args, _f=original, _key=key, **kwargs):
                t0 = time.perf_counter()
                try:
                    return _f(*args, **kwargs)
                finally:
                    self.total[_key] += time.perf_counter() - t0

            setattr(cls, name, timed)
        return self

    def __exit__(self, *exc):
        for cls, name, original in self._saved.values():
            setattr(cls, name, original)


def teleoperation(quick: bool) -> list[Item]:
    """The default teleoperation run (Panda, 6 s; 0.5 s with --quick) per 1 ms sample, against the period (goal: it
    runs faster than real time), broken down by part from one instrumented run: the master plant (simulate's RK4
    of the plant and the operator's hand force), the controller's own work (mapping, contact, channel, recording),
    the slave's IK (pink's QP), the slave's dynamics (computed torque and its aba plant); and the IK against
    pink.solve_ik itself on the same configuration and target."""
    import warnings

    from phantom_pin.model import load
    from phantom_pin.teleoperation import run_teleoperation
    from phantom_pin.teleoperation.controller import TeleoperationController
    from phantom_pin.teleoperation.slave_arm import SlaveArm, SlaveController

    model = load()
    duration = 0.5 if quick else 6.0
    n = int(round(duration / 1e-3)) + 1
    warnings.simplefilter("ignore")
    run_teleoperation("panda", duration=0.05, model=model)  # the compiled faces, the arm's files
    loop = float("inf")
    for _ in range(1 if quick else 3):
        t0 = time.perf_counter()
        run_teleoperation("panda", duration=duration, model=model)
        loop = min(loop, (time.perf_counter() - t0) / n)
    parts = {"controller": (TeleoperationController, "__call__"), "slave step": (SlaveController, "step"),
             "ik": (SlaveController, "reference"), "slave plant": (SlaveArm, "step")}
    best: dict[str, float] = {}
    for _ in range(1 if quick else 3):
        with _PartTimer(parts) as timer:
            t0 = time.perf_counter()
            run_teleoperation("panda", duration=duration, model=model)
            whole = time.perf_counter() - t0
        split = {"master plant": whole - timer.total["controller"], "slave IK": timer.total["ik"],
                 "slave dynamics": timer.total["slave step"] - timer.total["ik"] + timer.total["slave plant"],
                 "controller": timer.total["controller"] - timer.total["slave step"] - timer.total["slave plant"]}
        if not best or whole < best["whole"] * n:
            best = {k: v / n for k, v in split.items()} | {"whole": whole / n}
    # the IK against pink's own solve_ik, same configuration and target (a target 2 cm away: a typical step)
    arm = SlaveArm("panda")
    c = SlaveController(arm)
    c._target.translation = arm.end_effector_pose(arm.q_home).translation + np.array([0.01, 0.02, -0.01])
    c._frame_task.set_target(c._target)
    t = interleaved_min({"pink": lambda: c._pink.solve_ik(c._config, c._tasks, c.dt, solver="daqp", limits=c._limits),
                         "direct": c._ik.solve}, number=100 if quick else 1000, repeats=1 if quick else 15)
    sample, period = "us/sample", "the 1 ms period of a 1 kHz loop"
    items = [Item("teleoperation", f"run_teleoperation, Panda, {duration:g} s: per sample", loop, 1e-3, 1.0, sample,
                  period)]
    for key in ("master plant", "controller", "slave IK", "slave dynamics"):
        items.append(Item("teleoperation", f"  {key}: per sample (instrumented run)", best[key], best["whole"],
                          float("inf"), sample, "the instrumented run per sample"))
    items.append(Item("teleoperation", "slave IK: the QP built directly (slave_arm._PinkQP.solve)", t["direct"],
                      t["pink"], 0.5, "us/call", "pink.solve_ik, same state"))
    return items


GROUPS = {"per-call": per_call, "batch": batch, "start-up": start_up, "haptic-step": haptic_step,
          "plant": plant, "teleoperation": teleoperation}
_SCALE = {"us/call": 1e6, "us/sample": 1e6, "ns/state": 1e9, "ms": 1e3, "us/step": 1e6}


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import pinocchio as pin

    from phantom_pin.fast import kernels

    return (f"{cpu}, {os.cpu_count()} cores; Python {platform.python_version()}, numpy {np.__version__}, "
            f"pin {pin.__version__}; batch kernels: {kernels.backend_note()}")


def table(items: list[Item]) -> str:
    rows = ["| group | item | project | baseline (same process) | ratio | goal | met |", "|---|---|---|---|---|---|---|"]
    for it in items:
        s = _SCALE[it.unit]
        goal = "-" if it.goal == float("inf") else (f"<= {it.goal:g}" if it.goal >= 1 else f"<= 1/{1 / it.goal:g}")
        ratio = f"{it.ratio:.3f}" if it.ratio >= 0.1 else f"1/{1 / it.ratio:.1f}"
        met = "-" if it.goal == float("inf") else ("yes" if it.met else "**no**")
        rows.append(f"| {it.group} | {it.name} | {it.project * s:.3g} {it.unit} | {it.baseline * s:.3g} {it.unit} "
                    f"({it.baseline_name}) | {ratio} | {goal} | {met} |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smoke run: small sizes, one repeat (times meaningless)")
    ap.add_argument("--only", default=",".join(GROUPS), help=f"comma-separated groups of {list(GROUPS)}")
    args = ap.parse_args(argv)
    groups = [g.strip() for g in args.only.split(",") if g.strip()]
    unknown = [g for g in groups if g not in GROUPS]
    if unknown:
        ap.error(f"unknown group(s) {unknown}; choose from {list(GROUPS)}")
    print(f"machine: {machine()}")
    print(f"mode: {'quick (smoke run, times meaningless)' if args.quick else 'full'}; min of interleaved repeats\n")
    items: list[Item] = []
    for g in groups:
        t0 = time.perf_counter()
        items += GROUPS[g](args.quick)
        print(f"[{g}: {time.perf_counter() - t0:.1f} s]", file=sys.stderr)
    print(table(items))
    scored = [it for it in items if it.goal != float("inf")]
    print(f"\n{sum(it.met for it in scored)} of {len(scored)} goals met")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

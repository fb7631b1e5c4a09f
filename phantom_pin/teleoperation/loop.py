"""The master-slave loop: the master plant (phantom_pin.simulation) run with the teleoperation controller."""

from __future__ import annotations

import time

import numpy as np

from phantom_description.checks import as_bool, as_positive_float

from ..errors import TeleopError
from .channel import delay_samples
from .controller import TeleoperationController
from .environment import Table
from .mapping import WorkspaceMapping
from .passivity import check_passivity
from .result import TeleopResult
from .scene import default_setup

__all__ = ["run_teleoperation"]


def run_teleoperation(slave: str = "panda", duration: float = 6.0, dt: float = 1e-3, hand=None,
                      mapping: WorkspaceMapping | None = None, table: Table | None = None, model=None,
                      feedback_damping: float | None = None, friction="smooth", torque_limit: str = "peak",
                      encoder: bool = True, slave_substeps: int = 1,
                      slave_gains: tuple[float, float] = (2500.0, 100.0),
                      damping_deadband: bool = True, orientation: bool = False, delay: float = 0.0,
                      passivity: str | None = None) -> TeleopResult:
    """Run the master-slave loop (phantom_pin.teleoperation) for ``duration`` [s] at period ``dt`` [s].

    ``slave``: 'panda' or 'ur5'; ``hand``: a :class:`ScriptedHand` / :class:`RecordedHand` (default: the
    scripted run of :func:`default_setup`); ``mapping``, ``table``: defaults from :func:`default_setup`;
    ``model``: the master (``phantom_pin.load()``); ``feedback_damping`` b_fb [N s/m] of the contact damping
    (default 4 K_m dt, K_m = s_f s k); ``friction``: the master plant's friction (False, True, 'smooth');
    ``torque_limit``: the master's motor limit, 'peak' (default: the stall torque; the default 6 s run never heats
    a winding enough for the thermal limit to cut, docs/control.md), 'continuous', or 'thermal' (phantom_pin.thermal:
    the peak while the modelled windings are cool, cut back smoothly so that they never exceed their maximum; the
    result then holds ``winding_temperature`` and its CSV three more columns); ``encoder``: the controller sees the master's angles
    rounded to the encoder quantum and their backward-difference velocity (else the true state);
    ``slave_substeps``: physics substeps of the slave per sample; ``slave_gains``: (kp [s^-2], kd [s^-1]);
    ``damping_deadband``: the contact damping ignores one encoder count per sample (phantom_pin.teleoperation).
    ``orientation``: the stylus's orientation drives the slave's end effector through the clutch (the master
    from ``phantom_pin.load(gimbal=True)``, the default then; the default hand turns the stylus;
    :class:`TeleoperationController`, docs/teleoperation.md); the result then holds the orientations, the CSV
    their quaternions and the summary the orientation tracking error.
    ``damping_deadband``: the contact damping ignores one encoder count per sample (phantom_pin.teleoperation);
    ``delay``: the added one-way transport delay [s] of both channels, a whole multiple of ``dt`` and at most
    ``duration`` (phantom_pin.teleoperation.channel; 0: the loop's own sample only, the run of before bit for
    bit); ``passivity``: None or 'tdpa', the time-domain passivity observer and controller at both ports of the
    delayed channel (phantom_pin.teleoperation.passivity; the result then carries the energies).

    The master is phantom_pin.simulation's plant (joint stops, motor saturation recorded and warned with
    :class:`phantom_description.actuation.SaturationWarning`, the hand as ``tool_force``), integrated by RK4
    with the controller :class:`TeleoperationController` sampled and held (``zero_order_hold``); the
    controller advances the slave by one sample at each call.
    """
    from ..model import PhantomModel, load
    from ..simulation import simulate
    from ..thermal import LIMITS
    from .slave_arm import SLAVE_ARMS, SlaveArm

    if slave not in SLAVE_ARMS:
        raise TeleopError(f"slave must be one of {sorted(SLAVE_ARMS)}, got {slave!r}")
    if torque_limit not in LIMITS:
        raise TeleopError(f"torque_limit must be one of {LIMITS}, got {torque_limit!r}")
    duration, dt = as_positive_float(duration, "duration", error=TeleopError), as_positive_float(dt, "dt", error=TeleopError)
    n = int(round(duration / dt))
    if n < 1 or abs(n * dt - duration) > 1e-9 * duration:
        raise TeleopError(f"dt = {dt} s must divide duration = {duration} s")
    orientation = as_bool(orientation, "orientation", error=TeleopError)
    encoder = as_bool(encoder, "encoder", error=TeleopError)
    damping_deadband = as_bool(damping_deadband, "damping_deadband", error=TeleopError)
    d = delay_samples(delay, dt)
    if d > n:
        raise TeleopError(f"delay must be at most duration = {duration} s (nothing would arrive), got {delay!r} s")
    passivity = check_passivity(passivity)
    if model is None:
        model = load(gimbal=True) if orientation else load()
    elif not isinstance(model, PhantomModel):
        raise TeleopError(f"model must be a PhantomModel (phantom_pin.load()), got {type(model).__name__}")
    if orientation and model.stylus is None:
        raise TeleopError("orientation=True needs the master's stylus gimbal: model=phantom_pin.load(gimbal=True)")
    arm = SlaveArm(slave)
    d_mapping, d_table, d_hand = (default_setup(model, arm, duration=duration, orientation=True) if orientation
                                  else default_setup(model, arm, duration=duration))
    mapping = d_mapping if mapping is None else mapping
    table = d_table if table is None else table
    hand = d_hand if hand is None else hand
    ctrl = TeleoperationController(model, arm, mapping, table, hand, dt, feedback_damping, slave_substeps,
                                   slave_gains, damping_deadband, orientation=orientation, delay_samples=d,
                                   passivity=passivity)
    fast = model.fast

    stage = {}  # sample time -> (theta, dtheta, force) of its last call: simulate's record asks again at the end

    def hand_force(t, theta, dtheta):
        seen = stage.get(t)
        if seen is not None and np.array_equal(seen[0], theta) and np.array_equal(seen[1], dtheta):
            return seen[2].copy()
        p, J = fast.tool_point_jacobian(theta)
        f = hand.force(t, p, J @ dtheta)
        k = t / dt
        if abs(k - round(k)) < 1e-6:  # the first stage of a step (RK4's midpoints are never asked again)
            stage[t] = (theta.copy(), dtheta.copy(), np.array(f, dtype=float))
        return f

    theta0 = np.asarray(model.theta_limits, float).mean(axis=1)  # mid-range: the master box centre
    start = time.perf_counter()
    sim = simulate(model, theta0, np.zeros(3), duration, dt, tau=ctrl, friction=friction, method="rk4",
                   zero_order_hold=True, motor_limit=torque_limit, tool_force=hand_force, encoder=encoder,
                   velocity_estimate="backward_difference" if encoder else "exact")
    wall = time.perf_counter() - start
    rec = ctrl.recorded()
    if rec["slave"].shape[0] != n + 1:
        raise RuntimeError(f"controller called {rec['slave'].shape[0]} times for {n + 1} samples")
    master = np.array([fast.tool_point(th) for th in sim.theta])  # the same forward kinematics, no Jacobian
    extra = {}
    if orientation:  # the stylus frame of the true state: the arm's true angles and the gimbal's
        extra = dict(gimbal=rec["gimbal"], gimbal_stop=rec["gimbal_stop"], rotation_target=rec["rotation_target"],
                     slave_rotation=rec["slave_rotation"], master_rotation_seen=rec["master_rotation_seen"],
                     master_rotation=np.array([model.stylus.rotation(th, g) for th, g in zip(sim.theta, rec["gimbal"])]))
    return TeleopResult(
        slave_name=slave, dt=dt, times=sim.times, theta=sim.theta, dtheta=sim.dtheta, master=master,
        hand=sim.tool_force, force=rec["force"], damping=rec["damping"], tau=sim.tau, saturated=sim.saturated,
        q=rec["q"], slave=rec["slave"], target=rec["target"], env_force=rec["env"], penetration=rec["penetration"],
        clutch=rec["clutch"], mapping=mapping, table=table, slave_saturated_steps=ctrl.slave.n_saturated,
        slave_within_limits=bool(ctrl.limit_margin >= -1e-9), slave_limit_margin=ctrl.limit_margin,
        wall_time=wall, master_seen=rec["master_seen"], tau_command=sim.tau_command,
        winding_temperature=sim.winding_temperature, delay=d * dt, passivity=passivity,
        **{k: rec.get(k) for k in ("command", "passivity_force", "energy_master", "energy_slave", "dissipated_master",
                                   "dissipated_slave")}, **extra)

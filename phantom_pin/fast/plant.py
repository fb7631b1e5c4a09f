"""The compiled plant: phantom_pin.simulation's plant and its built-in controllers run as one compiled loop.

phantom_pin.simulation.simulate (and simulate_batch, phantom_pin.stability) run here whenever everything in a run
can be written as numbers: the plant (eq. 7 of a model's backend, its friction: none, eq. 11, smooth, or stick-slip,
the joint stops, the reflected rotor inertia, a constant tool force J_p^T F, the encoder's quantisation, the
zero-order hold and the backward-difference velocity, the motor saturation with its record, the energy
bookkeeping) and a controller made of the built-in laws of phantom_pin.control and their sums. Each of those
describes itself as a :class:`Law` (``Controller.compiled_law``); this module packs a run, or many, into the arrays
of phantom_pin.fast._numba's plant (``phantom_pin.fast._numba.PLANT``, its layouts are that module's constants),
runs them (chunks of runs in threads: the loop releases the GIL) and hands the records back. It knows numbers, not
controllers: nothing here imports phantom_pin.control or phantom_pin.simulation (the layers point one way), and a
law's Python owner is written back through the law's own ``done`` callback.

The loop is the Python path's, operation for operation where that path computes with Python floats or with this
package's compiled one-state functions (stops, saturation, thermal limit, integrators, encoder, forward dynamics);
where the Python path uses numpy (tanh, 3 x 3 products, dot products) the results agree to rounding
(tests/test_compiled_plant.py). Not public API: phantom_pin.simulation is.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

__all__ = ["Law", "Limit", "Case", "Records", "MAX_REFERENCE_ROWS", "module", "constant", "gravity",
           "friction_compensation", "wall", "spring", "computed_torque", "total", "saturation", "delay",
           "constant_limit", "thermal_limit", "law_times", "run", "finish"]

#: Most evaluations of a tabulated reference (a computed-torque law's, 9 floats each: 216 MB) in one run; beyond, the
#: Python path runs (phantom_pin.simulation says why).
MAX_REFERENCE_ROWS = 3_000_000


def module() -> Any:
    """phantom_pin.fast._numba (numba's import on the first call), or None when numba is not importable."""
    from . import kernels

    return kernels._load()


@dataclass(eq=False)
class Law:
    """A controller as the compiled plant runs it: ``kind`` (a node of phantom_pin.fast._numba's ``_law``),
    ``params`` (floats), ``children`` (a sum's terms, the law a saturation or a delay wraps), ``state`` (floats: a
    saturation's record, a delay's memory), ``done(state) -> [(message, category), ...]`` (writes the final state back
    to the Python object and returns the warnings it owes), ``reference`` (a computed torque's t -> (theta_d,
    dtheta_d, ddtheta_d), tabulated at the times the plant asks), ``arg`` (a delay's samples), ``owner`` (the Python
    object, which may appear once in a run)."""

    kind: int
    params: np.ndarray
    children: tuple = ()
    state: np.ndarray | None = None
    done: Callable[[dict], list] | None = None
    reference: Callable | None = None
    arg: int = 0
    owner: Any = None
    limit: Any = None  # a saturation's Limit


@dataclass(eq=False)
class Limit:
    """A saturation's limit as the compiled plant runs it (the plant's ``motor_limit`` or a MotorSaturation's):
    ``params`` (constant torques or the thermal limit's coefficients), ``state`` (the thermal network's), ``done``
    (writes the thermal state back), ``owner`` (the Python limit object)."""

    params: np.ndarray
    thermal: dict | None = None
    done: Callable[[dict], None] | None = None
    owner: Any = None


def _f(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float).reshape(-1)


def constant(tau) -> Law:
    """A constant torque (3,) [N m] (``simulate(tau=array)``, or zero for ``tau=None``)."""
    return Law(module().K_CONSTANT, _f(tau))


def gravity(constants) -> Law:
    """GravityCompensation: N(theta) of eq. (7) of the model whose constant vector (phantom_pin.fast.backend) is
    given (its base parameters, Table 2 through the closed form)."""
    return Law(module().K_GRAVITY, _f(constants))


def friction_compensation(coulomb, viscous, velocity_scale: float, mode: int, deadband: float) -> Law:
    """FrictionCompensation: phantom_pin.friction.friction_torque(dtheta, coulomb, viscous, velocity_scale, mode,
    deadband)."""
    return Law(module().K_FRICTION, np.concatenate([_f(coulomb), _f(viscous), [velocity_scale, mode, deadband]]))


def wall(constants, point, normal, stiffness: float, damping: float) -> Law:
    """VirtualWall of the model whose constant vector is given: F = max(0, K d - B v_n) n while the tool point p of
    eq. (4) is at depth d = -(p - point) . n > 0, tau = J_p^T F (J_p = dp/dtheta)."""
    return Law(module().K_WALL, np.concatenate([_f(constants), _f(point), _f(normal), [stiffness, damping]]))


def spring(constants, anchor, stiffness: float, damping: float, projector) -> Law:
    """Spring (to a point or a line: ``projector`` the 3 x 3 P) of the model whose constant vector is given."""
    return Law(module().K_SPRING, np.concatenate([_f(constants), _f(anchor), [stiffness, damping], _f(projector)]))


def computed_torque(constants, kp, kd, reference: Callable) -> Law:
    """ComputedTorque of the model whose constant vector is given, tau = M(theta) a + C dtheta + N of eq. (7) with
    a = ddtheta_d + kd (dtheta_d - dtheta) + kp (theta_d - theta); ``reference`` is tabulated at the times asked."""
    return Law(module().K_COMPUTED_TORQUE, np.concatenate([_f(constants), _f(kp), _f(kd)]), reference=reference)


def total(terms) -> Law:
    """A Sum: its terms' torques added left to right."""
    terms = tuple(terms)
    return Law(module().K_SUM, np.zeros(0), children=terms, arg=len(terms))


def _record_state(record: dict, thermal: dict | None) -> np.ndarray:
    mod = module()
    s = np.full(mod.SS_SIZE, np.nan)
    if thermal is not None:
        s[mod.SS_TW:mod.SS_TW + 3] = thermal["tw"]
        s[mod.SS_TH:mod.SS_TH + 3] = thermal["th"]
        s[mod.SS_TLAST] = np.nan if thermal["t_last"] is None else thermal["t_last"]
        s[mod.SS_APPLIED:mod.SS_APPLIED + 3] = 0.0 if thermal["applied"] is None else thermal["applied"]
        s[mod.SS_HOTTEST:mod.SS_HOTTEST + 3] = np.nan if thermal["hottest"] is None else thermal["hottest"]
    else:
        s[mod.SS_TW:mod.SS_TW + 6] = 0.0
    s[mod.SS_COUNT:mod.SS_COUNT + 3] = record["count"]
    s[mod.SS_CALLS] = record["calls"]
    s[mod.SS_FIRST] = np.nan if record["first_time"] is None else record["first_time"]
    s[mod.SS_LAST] = np.nan if record["last_time"] is None else record["last_time"]
    for key, off in (("first_allowed", mod.SS_FIRST_ALLOWED), ("lowest_allowed", mod.SS_LOWEST),
                     ("allowed", mod.SS_ALLOWED)):
        s[off:off + 3] = np.nan if record[key] is None else record[key]
    s[mod.SS_PEAK:mod.SS_PEAK + 3] = record["peak_command"]
    s[mod.SS_LAST_SAT:mod.SS_LAST_SAT + 3] = record["last_saturated"]
    s[mod.SS_WARNED] = float(bool(record["warned"]))
    s[mod.SS_SNAP] = 0.0
    return s


def _none(x: float):
    return None if np.isnan(x) else float(x)


def _vec_or_none(x: np.ndarray):
    return None if np.isnan(x[0]) else x.copy()


def read_record(s: np.ndarray) -> dict:
    """A saturation's state vector as the record of phantom_pin.control.Saturation (NaN as None), with ``thermal``
    (the network's and the limit's state) and ``snapshot`` (the record at the first clip, for its warning; or None)."""
    mod = module()
    snap = None
    o = mod.SS_SNAP
    if s[o] != 0.0:
        snap = {"calls": int(s[o + 1]), "count": s[o + 2:o + 5].astype(int), "peak_command": s[o + 5:o + 8].copy(),
                "lowest_allowed": _vec_or_none(s[o + 8:o + 11]), "first_time": _none(s[o + 11]),
                "first_allowed": _vec_or_none(s[o + 12:o + 15]), "hottest": s[o + 15:o + 18].copy(),
                "winding": s[o + 18:o + 21].copy()}
    return {
        "count": s[mod.SS_COUNT:mod.SS_COUNT + 3].astype(int), "calls": int(s[mod.SS_CALLS]),
        "first_time": _none(s[mod.SS_FIRST]), "last_time": _none(s[mod.SS_LAST]),
        "first_allowed": _vec_or_none(s[mod.SS_FIRST_ALLOWED:mod.SS_FIRST_ALLOWED + 3]),
        "lowest_allowed": _vec_or_none(s[mod.SS_LOWEST:mod.SS_LOWEST + 3]),
        "allowed": _vec_or_none(s[mod.SS_ALLOWED:mod.SS_ALLOWED + 3]),
        "peak_command": s[mod.SS_PEAK:mod.SS_PEAK + 3].copy(),
        "last_saturated": s[mod.SS_LAST_SAT:mod.SS_LAST_SAT + 3] != 0.0, "warned": bool(s[mod.SS_WARNED]),
        "thermal": {"tw": s[mod.SS_TW:mod.SS_TW + 3].tolist(), "th": s[mod.SS_TH:mod.SS_TH + 3].tolist(),
                    "t_last": _none(s[mod.SS_TLAST]), "applied": s[mod.SS_APPLIED:mod.SS_APPLIED + 3].copy(),
                    "hottest": _vec_or_none(s[mod.SS_HOTTEST:mod.SS_HOTTEST + 3])},
        "snapshot": snap,
    }


def saturation(term: Law, limit: Limit, record: dict, warn: bool, done: Callable[[dict], list],
               owner: Any) -> Law:
    """A MotorSaturation of ``term``: every call a sample of its Saturation (``record``: its fields count, calls,
    first_time, last_time, first_allowed, lowest_allowed, allowed, peak_command, last_saturated, warned; ``warn``: it
    warns at its first clip). ``done(read_record(state))`` writes it back."""
    mod = module()

    def finish(s: np.ndarray) -> list:
        rec = read_record(s)
        if limit.done is not None:
            limit.done(rec["thermal"])
        return done(rec)

    return Law(mod.K_SATURATION, _limit_params(limit, warn), children=(term,),
               state=_record_state(record, limit.thermal), done=finish, owner=owner, limit=limit)


def delay(term: Law, samples: int, initial, done: Callable[[int, list], None], owner: Any) -> Law:
    """A ComputationDelay of ``term`` by ``samples`` samples (``initial`` (3,) or None: the first command).
    ``done(next_sample, buffer)`` writes its memory back as ComputationDelay keeps it."""
    d = int(samples)
    params = np.concatenate([[0.0 if initial is None else 1.0], np.zeros(3) if initial is None else _f(initial)])

    def finish(s: np.ndarray) -> list:
        k = int(s[0])  # calls made: samples 0 .. k - 1
        ring = s[4:4 + 3 * (d + 1)].reshape(d + 1, 3)
        buffer: list = [None] * k
        for j in range(max(0, k - d), k):  # the commands not yet returned (ComputationDelay sets the others None)
            buffer[j] = ring[j % (d + 1)].copy()
        if k and k <= d:
            buffer[0] = s[1:4].copy()
        done(k, buffer)
        return []

    return Law(module().K_DELAY, params, children=(term,), state=np.zeros(4 + 3 * (d + 1)), done=finish, arg=d,
               owner=owner)


def constant_limit(torque, owner: Any = None) -> Limit:
    """A constant torque limit (3,) [N m on theta] (control.MotorLimit: peak or continuous)."""
    mod = module()
    p = np.zeros(mod.SL_SIZE)
    p[mod.SL_KIND] = 1.0
    p[mod.SL_TORQUE:mod.SL_TORQUE + 3] = _f(torque)
    return Limit(p, owner=owner)


def thermal_limit(coefficients, r0: float, r1: float, decay: float, rise_max: float, ambient: float, dt: float,
                  peak, amp, state: dict, done: Callable[[dict], None], owner: Any) -> Limit:
    """phantom_pin.thermal.ThermalLimit as numbers: ``coefficients`` (a00, a01, a10, a11, gw, gh) of one sample of
    ``dt`` [s], copper's r0 + r1 (T - T_a), the barrier's decay and maximum rise [K], ``ambient`` [degC], ``peak``
    [N m] and ``amp`` [A per N m] per motor; ``state``: tw, th (rises [K]), t_last, applied, hottest (or None)."""
    mod = module()
    p = np.zeros(mod.SL_SIZE)
    p[mod.SL_KIND] = 2.0
    p[mod.SL_THERMAL:mod.SL_THERMAL + 12] = [*coefficients, r0, r1, decay, rise_max, ambient, dt]
    p[mod.SL_PEAK:mod.SL_PEAK + 3] = _f(peak)
    p[mod.SL_AMP:mod.SL_AMP + 3] = _f(amp)
    p[mod.SL_STATEFUL] = 1.0
    return Limit(p, thermal=dict(state), done=done, owner=owner)


def _limit_params(limit: Limit, warn: bool) -> np.ndarray:
    p = limit.params.copy()
    p[module().SL_WARN] = 1.0 if warn else 0.0
    return p


@dataclass(eq=False)
class Case:
    """One run as numbers: the plant's ``constants`` (its backend's vector), start, integrator (``method`` 0 RK4, 1
    semi-implicit Euler, 2 Moreau's midpoint; ``zero_order_hold``, ``substeps``), ``friction`` mode (0, 1, 2) or
    ``stiction`` (coulomb, static, viscous (3,) each, stick_speed, iterations), ``stops`` (stiffness, damping, skin)
    or None, ``tool_force`` (3,) or None, ``quantum`` (3,) or None (encoder off), ``backward`` (the velocity
    estimate), ``rotor`` (3,) or None, ``limit`` (the plant's saturation) or None, and the ``law``."""

    constants: np.ndarray
    theta0: np.ndarray
    dtheta0: np.ndarray
    law: Law
    method: int = 0
    zero_order_hold: bool = False
    substeps: int = 1
    friction: int = 0
    stiction: tuple | None = None
    stops: tuple | None = None
    tool_force: np.ndarray | None = None
    quantum: np.ndarray | None = None
    backward: bool = False
    rotor: np.ndarray | None = None
    limit: Limit | None = None
    nodes: list = field(default_factory=list)  # the law in post-order (filled by run)


def law_times(n: int, dt: float, substeps: int, method: int, zero_order_hold: bool) -> np.ndarray:
    """The times [s] at which the compiled plant evaluates the law, in order (its loop's own float operations):
    every sample k dt, then per plant step the stages that call it (RK4 without the hold: t_s + h/2 twice and t_s + h,
    and t_s from the second substep; Euler and Moreau without the hold: t_s from the second substep)."""
    t = np.arange(n + 1) * dt
    if zero_order_hold:
        return t
    m = int(substeps)
    h = dt / m
    ts = t[:n, None] + np.arange(m) * h  # (n, m): t + j h
    if method == 0:
        stages = np.stack([ts, ts + 0.5 * h, ts + 0.5 * h, ts + h], axis=-1)  # (n, m, 4)
        stages = stages.reshape(n, 4 * m)[:, 1:]  # the first substep's first stage reuses the sample's torque
    else:
        stages = ts[:, 1:]
    return np.concatenate([np.concatenate([t[:n, None], stages], axis=1).reshape(-1), t[n:]])


def reference_rows(n: int, dt: float, substeps: int, method: int, zero_order_hold: bool) -> int:
    """How many times the plant evaluates the law in a run (the rows of a tabulated reference)."""
    if zero_order_hold:
        return n + 1
    per_step = (4 * substeps - 1) if method == 0 else (substeps - 1)
    return n + 1 + n * per_step


def _post_order(law: Law, out: list) -> None:
    for c in law.children:
        _post_order(c, out)
    out.append(law)


@dataclass
class Records:
    """What :func:`run` returns: the records (N, n + 1, ...) and per run its ``status`` (phantom_pin.fast._numba's
    ST_*) and ``info`` (the time of a divergence)."""

    theta: np.ndarray
    dtheta: np.ndarray
    tau: np.ndarray
    command: np.ndarray | None
    saturated: np.ndarray
    theta_measured: np.ndarray | None
    dtheta_measured: np.ndarray | None
    work: np.ndarray | None
    winding: np.ndarray | None
    stop_torque: np.ndarray | None
    stop_potential: np.ndarray | None
    tool_point: np.ndarray | None
    status: np.ndarray
    info: np.ndarray
    states: list  # per run: the nodes' final state vectors
    plant_state: np.ndarray


def run(cases: list[Case], n: int, dt: float, full: bool = True, tool_point: bool = False,
        num_threads: int = 1) -> Records:
    """Run every case for n samples of dt [s] in the compiled plant: one call, chunks of cases in ``num_threads``
    threads. ``full``: all of simulate's records (else theta, dtheta, tau and saturated); ``tool_point``: the
    true tool point at each sample too. Nothing is written back (:func:`finish` does, per run)."""
    mod = module()
    N = len(cases)
    nodes_per = []
    for case in cases:
        nodes: list = []
        _post_order(case.law, nodes)
        case.nodes = nodes
        nodes_per.append(nodes)
    K = max(len(x) for x in nodes_per)
    P = max(sum(x.params.size for x in nodes) for nodes in nodes_per) or 1
    S = max(sum(0 if x.state is None else x.state.size for x in nodes) for nodes in nodes_per) or 1
    rows = [reference_rows(n, dt, c.substeps, c.method, c.zero_order_hold) for c in cases]
    R = max(sum(x.reference is not None for x in nodes) * r for nodes, r in zip(nodes_per, rows)) or 1
    ci = np.zeros((N, mod.CI_SIZE), dtype=np.int64)
    cf = np.zeros((N, mod.CF_SIZE))
    x0 = np.empty((N, 6))
    nd = np.zeros((N, K, mod.NODE_SIZE), dtype=np.int64)
    npar = np.zeros((N, P))
    nst = np.zeros((N, S))
    ref = np.zeros((N, R, 9))
    ps = np.zeros((N, mod.SS_SIZE))
    thermal_plant = False
    for i, (case, nodes) in enumerate(zip(cases, nodes_per)):
        row = ci[i]
        row[mod.CI_METHOD], row[mod.CI_ZOH], row[mod.CI_SUBSTEPS] = case.method, case.zero_order_hold, case.substeps
        row[mod.CI_FRICTION], row[mod.CI_STICTION] = case.friction, case.stiction is not None
        row[mod.CI_STOPS], row[mod.CI_TOOL] = case.stops is not None, case.tool_force is not None
        row[mod.CI_ENCODER], row[mod.CI_BACKWARD] = case.quantum is not None, case.backward
        row[mod.CI_ROTOR], row[mod.CI_NODES] = case.rotor is not None, len(nodes)
        row[mod.CI_FULL], row[mod.CI_TOOL_POINT] = full, tool_point
        c = cf[i]
        c[0:36] = case.constants
        if case.stops is not None:
            c[mod.CF_STOPS:mod.CF_STOPS + 3] = case.stops
        if case.tool_force is not None:
            c[mod.CF_TOOL:mod.CF_TOOL + 3] = case.tool_force
        if case.rotor is not None:
            c[mod.CF_ROTOR:mod.CF_ROTOR + 3] = case.rotor
        if case.quantum is not None:
            c[mod.CF_QUANTUM:mod.CF_QUANTUM + 3] = case.quantum
        if case.stiction is not None:
            coulomb, static, viscous, stick_speed, iterations = case.stiction
            c[mod.CF_STICTION:mod.CF_STICTION + 11] = [*coulomb, *static, *viscous, stick_speed, iterations]
        if case.limit is not None:
            row[mod.CI_LIMIT] = 2 if case.limit.thermal is not None else 1
            thermal_plant = thermal_plant or case.limit.thermal is not None
            c[mod.CF_LIMIT:mod.CF_SIZE] = _limit_params(case.limit, False)
            ps[i] = _record_state({"count": np.zeros(3), "calls": 0, "first_time": None, "last_time": None,
                                   "first_allowed": None, "lowest_allowed": None, "allowed": None,
                                   "peak_command": np.zeros(3), "last_saturated": np.zeros(3), "warned": False},
                                  case.limit.thermal)
        x0[i, :3], x0[i, 3:] = case.theta0, case.dtheta0
        po = so = 0
        for q, node in enumerate(nodes):
            nd[i, q] = (node.kind, po, so, node.arg, 0)
            npar[i, po:po + node.params.size] = node.params
            po += node.params.size
            if node.state is not None:
                nst[i, so:so + node.state.size] = node.state
                so += node.state.size
        r0 = 0
        times = None
        for q, node in enumerate(nodes):
            if node.reference is not None:
                if times is None:
                    times = law_times(n, dt, case.substeps, case.method, case.zero_order_hold).tolist()
                nd[i, q, mod.NODE_REF] = r0
                ref[i, r0:r0 + rows[i]] = _tabulate(node.reference, times)
                r0 += rows[i]
    shape = (N, n + 1, 3)
    small = (N, 1, 3)
    theta, dtheta, tau = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    cmd = np.zeros(shape) if full else np.zeros(small)
    sat = np.zeros(shape, dtype=bool)
    thm, dthm = (np.zeros(shape), np.zeros(shape)) if full else (np.zeros(small), np.zeros(small))
    work = np.zeros((N, n + 1, 5)) if full else np.zeros((N, 1, 5))
    wind = np.zeros(shape) if (full and thermal_plant) else np.zeros(small)
    stop_tau = np.zeros(shape) if full else np.zeros(small)
    stop_v = np.zeros((N, n + 1)) if full else np.zeros((N, 1))
    tool = np.zeros(shape) if tool_point else np.zeros(small)
    status = np.zeros(N, dtype=np.int64)
    info = np.zeros((N, 4))
    args = (n, float(dt), ci, cf, x0, nd, npar, nst, ref, ps, theta, dtheta, tau, cmd, sat, thm, dthm, work, wind,
            stop_tau, stop_v, tool, status, info)
    _threaded(mod.PLANT, N, num_threads, args)
    states = []
    for i, nodes in enumerate(nodes_per):
        so = 0
        per = []
        for node in nodes:
            if node.state is not None:
                per.append(nst[i, so:so + node.state.size].copy())
                so += node.state.size
            else:
                per.append(None)
        states.append(per)
    return Records(theta, dtheta, tau, cmd if full else None, sat, thm if full else None, dthm if full else None,
                   work if full else None, wind if (full and thermal_plant) else None, stop_tau if full else None,
                   stop_v if full else None, tool if tool_point else None, status, info, states, ps)


def _tabulate(reference: Callable, times: list) -> np.ndarray:
    out = np.empty((len(times), 9))
    for r, t in enumerate(times):
        qd, dqd, ddqd = reference(t)
        out[r, 0:3] = np.broadcast_to(np.asarray(qd, dtype=float), (3,))
        out[r, 3:6] = np.broadcast_to(np.asarray(dqd, dtype=float), (3,))
        out[r, 6:9] = np.broadcast_to(np.asarray(ddqd, dtype=float), (3,))
    return out


_pools: dict[int, Any] = {}


def _threaded(kernel, N: int, num_threads: int, args: tuple) -> None:
    """kernel(cases, *args) over chunks of the N cases in num_threads threads (the calling thread takes one)."""
    parts = max(1, min(int(num_threads), N))
    chunks = np.array_split(np.arange(N, dtype=np.int64), parts)
    if parts == 1:
        kernel(chunks[0], *args)
        return
    if parts not in _pools:
        from concurrent.futures import ThreadPoolExecutor

        _pools[parts] = ThreadPoolExecutor(max_workers=parts - 1, thread_name_prefix="phantom_pin_plant")
    futures = [_pools[parts].submit(kernel, chunk, *args) for chunk in chunks[1:]]
    kernel(chunks[0], *args)
    for f in futures:
        f.result()


def finish(case: Case, records: Records, i: int) -> list:
    """Write run i's final states back to the Python objects of its law and limit (their ``done`` callbacks); the
    warnings they owe, in the order the Python path would give them."""
    owed: list = []
    for node, state in zip(case.nodes, records.states[i]):
        if node.done is not None:
            owed += node.done(state) or []
    if case.limit is not None and case.limit.done is not None:
        case.limit.done(read_record(records.plant_state[i])["thermal"])
    return owed

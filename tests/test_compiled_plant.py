"""The compiled plant (phantom_pin.fast.plant) against simulate's Python path, the reference: every record, the
warnings and the controllers' written-back state, on the benchmark's run and on a run of each feature; and the
batch form (simulate_batch) and the stability studies built on it.

Tolerance: 1e-12 rad on theta (the issue asks 1e-9). The two paths compute the same operations except where the
Python path calls numpy (3 x 3 products, dot products, tanh), so they differ by round-off, grown by the dynamics
over the run; measured: 0 to 2.1e-15 rad on every run here (docs/performance.md). The exceptions, named where they
are tested: an event that round-off can flip (stick-slip's switch at |dtheta| <= stick_speed, a clip at the
limit) and an unstable run, which amplifies round-off like any other difference.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import phantom_pin.stability as stab
from phantom_description.errors import SaturationWarning
from phantom_pin.control import (
    ComputationDelay,
    ComputedTorque,
    FrictionCompensation,
    GravityCompensation,
    MotorSaturation,
    Spring,
    VirtualWall,
)
from phantom_pin.errors import FrictionWarning, JointLimitWarning
from phantom_pin.friction import Stiction
from phantom_pin.simulation import MAX_BATCH_SAMPLES, simulate, simulate_batch
from phantom_pin.thermal import ThermalLimit

pytest.importorskip("numba")

# rad: the issue asks 1e-9; measured 0 to 2.1e-15 on every run here (round-off only), so 1e-12 leaves room for
# another CPU's or compiler's contraction of a * b + c into one rounding while any real difference would show
TOL = 1e-12
TH0 = np.array([0.0, 0.3, 0.15])
UP = np.array([0.0, 1.0, 0.0])


def _warned(fn):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        out = fn()
    return out, [(x.category, str(x.message)) for x in w]


def both(model, *args, make=None, **kwargs):
    """simulate on both paths (``make()`` builds fresh controllers for each: they carry state): both results and
    their warnings, after checking the compiled one ran compiled."""
    out = {}
    for engine in ("compiled", "python"):
        if make is not None:
            kwargs["tau"] = make()
        r, w = _warned(lambda: simulate(model, *args, engine=engine, **kwargs))
        assert r.path == engine, r.path_note
        out[engine] = (r, w, kwargs.get("tau"))
    return out


def agree(out, tol=TOL):
    (c, wc, _), (p, wp, _) = out["compiled"], out["python"]
    assert np.abs(c.theta - p.theta).max() <= tol
    # the other records: the same run, so the same to the same round-off (velocities and torques scale it by the
    # run's frequencies, 1e3/s, and gains; 1e-6 is far below any physical difference and far above round-off)
    for name in ("dtheta", "tau", "tau_command", "theta_measured", "dtheta_measured", "stop_torque",
                 "stop_potential", "tool_force"):
        a, b = getattr(c, name), getattr(p, name)
        assert np.allclose(a, b, rtol=0, atol=1e-6), name
    assert np.array_equal(c.saturated, p.saturated)
    for k in c.work:
        assert np.allclose(c.work[k], p.work[k], rtol=0, atol=1e-9), k
    if p.winding_temperature is not None:
        assert np.allclose(c.winding_temperature, p.winding_temperature, rtol=0, atol=1e-9)
    assert wc == wp  # the same warnings, the same texts
    return c, p


def wall_law(model, K=2000.0, B=5.0, depth=0.002):
    p = model.tool_point(TH0)
    return GravityCompensation(model) + VirtualWall(model, p + depth * UP, UP, K, B)


def test_the_benchmarks_run_agrees(model):
    """The benchmark's run (5 s at 1 ms, gravity compensation + a 2 kN/m, 5 N s/m wall pushed into, smooth
    friction, stops, peak limit, RK4, zero-order hold): the same trajectory to 1e-9 rad, compiled."""
    out = both(model, TH0, np.zeros(3), 5.0, 1e-3, tau=wall_law(model), friction="smooth", zero_order_hold=True)
    c, p = agree(out)
    assert np.ptp(c.theta[:, 1]) > 1e-3  # the wall pushed the arm: a run that tests something


@pytest.mark.parametrize("method", ["rk4", "semi_implicit_euler", "moreau_midpoint"])
@pytest.mark.parametrize("zoh", [False, True])
def test_each_method_with_and_without_the_hold(model, method, zoh):
    """Every integrator, continuous-time law (the controller at every stage, two substeps) and sampled: a wall,
    a spring, a computed torque on a moving reference (tabulated at each method's stage times) and eq. (11)'s
    friction, fed forward (sgn outside a deadband, and tanh) and in the plant."""
    anchor = model.tool_point(TH0) + [0.004, -0.003, 0.002]

    def ref(t):
        return TH0 + 0.05 * np.sin(7 * t), 0.35 * np.cos(7 * t) * np.ones(3), -2.45 * np.sin(7 * t) * np.ones(3)

    def make():
        return (wall_law(model, 5000.0, 2.0) + Spring(model, anchor, 300.0, 1.0)
                + FrictionCompensation(model, deadband=1e-3) + ComputedTorque(model, ref, 100.0, 10.0)
                + FrictionCompensation(model, viscous="identified", coulomb_gain=0.5))

    agree(both(model, TH0, [0.2, -0.1, 0.3], 0.3, 1e-3, make=make, friction=True, method=method,
               zero_order_hold=zoh, substeps=2))


def test_encoder_backward_difference_delay_and_tool_force(model):
    """The encoder's quantisation, the backward-difference velocity, a computation delay of 2 samples and a
    constant hand force."""
    def make():
        return ComputationDelay(wall_law(model, 3000.0, 3.0), 2, 1e-3)

    out = both(model, TH0, np.zeros(3), 0.5, 1e-3, make=make, friction="smooth", zero_order_hold=True, encoder=True,
               velocity_estimate="backward_difference", tool_force=[0.0, -2.0, 0.5])
    c, p = agree(out)
    assert not np.array_equal(c.theta_measured, c.theta)  # quantised
    # the delay's memory written back alike: the next calls answer the same
    dc, dp = out["compiled"][2], out["python"][2]
    assert dc._next == dp._next
    assert all((a is None and b is None) or np.allclose(a, b, rtol=0, atol=1e-12)
               for a, b in zip(dc._buffer, dp._buffer))


def test_stops_and_rotor_inertia(model):
    """A passive fall onto the joint stops (theta2's lower limit) with the reflected rotor inertia: the stops'
    torque, potential and dissipation."""
    lo = np.array(model.theta_limits)[1, 0]
    out = both(model, [0.3, lo + 0.05, 0.3], [0.0, -3.0, 0.0], 0.3, 1e-3, rotor_inertia=True, friction="smooth")
    c, _ = agree(out)
    assert np.any(c.stop_torque != 0.0)


def test_computed_torque_spring_to_a_line(model):
    """Computed torque on a moving reference (tabulated at the stages' times) plus a spring to a line."""
    def ref(t):
        return TH0 + 0.1 * np.sin(5 * t), 0.5 * np.cos(5 * t) * np.ones(3), -2.5 * np.sin(5 * t) * np.ones(3)

    def make():
        return ComputedTorque(model, ref, 400.0, 40.0) + Spring(model, model.tool_point(TH0), 100.0, 0.5, [1, 0, 0])

    agree(both(model, TH0, np.zeros(3), 0.3, 1e-3, make=make, friction="smooth", substeps=2))


@pytest.mark.parametrize("limit", ["peak", "continuous", "thermal"])
def test_saturation_record_and_warnings(model, limit):
    """A MotorSaturation of a stiff deep wall (it clips): the record written back alike, its warning and the
    plant's with the same text on both paths."""
    def make():
        law = wall_law(model, 20000.0, 0.0, depth=0.02)
        return MotorSaturation(law, limit, dt=1e-3) if limit != "thermal" else MotorSaturation(law, "thermal")

    out = both(model, TH0, np.zeros(3), 0.2, 1e-3, make=make, zero_order_hold=True, motor_limit="continuous")
    agree(out)
    mc, mp = out["compiled"][2], out["python"][2]
    assert mc.count.sum() > 0
    assert np.array_equal(mc.count, mp.count) and mc.calls == mp.calls and mc.first_time == mp.first_time
    assert np.allclose(mc.peak_command, mp.peak_command, rtol=0, atol=1e-9)
    assert any(cat is SaturationWarning for cat, _ in out["compiled"][1])


def test_thermal_limit_of_the_plant(model):
    """motor_limit='thermal': the windings heat alike (a long peak push, 2 s), the limit's state written back."""
    tc, tp = ThermalLimit.from_data(), ThermalLimit.from_data()
    push = np.array([0.0, 1.2, 1.2])
    out = {}
    for engine, th in (("compiled", tc), ("python", tp)):
        r, w = _warned(lambda: simulate(model, TH0, np.zeros(3), 2.0, 1e-3, tau=push, motor_limit="thermal",
                                        thermal=th, zero_order_hold=True, engine=engine))
        assert r.path == engine
        out[engine] = (r, w, None)
    c, _ = agree(out)
    assert c.winding_temperature[-1].max() > c.winding_temperature[0].max() + 1.0
    assert np.allclose(tc.winding_temperature, tp.winding_temperature, rtol=0, atol=1e-9)


def test_stick_slip_agrees_until_an_event_flips(model):
    """Stick-slip (Moreau's midpoint, the velocity-level impulse): the same run to 1e-9 rad here. Where a joint's
    speed crosses stick_speed (1e-6 rad/s) within round-off of it, the two paths may take different branches
    (static vs sliding friction) and then differ by a physical amount: that is the one documented exception."""
    st = Stiction.from_friction(model.friction_model, static_ratio=1.5)
    agree(both(model, TH0, [0.3, 0.0, -0.2], 0.3, 1e-3, tau=GravityCompensation(model), friction=st,
               method="moreau_midpoint", substeps=2))


def test_warnings_of_the_plant_are_the_same(model):
    """Stops off (the joint-limit warning at the same time), a fast run (friction's dissipative range)."""
    lo = np.array(model.theta_limits)[1, 0]
    out = both(model, [0.0, lo + 0.02, 0.3], [0.0, -40.0, 0.0], 0.05, 1e-3, stops=False, friction=True)
    agree(out)
    cats = {cat for cat, _ in out["compiled"][1]}
    assert JointLimitWarning in cats and FrictionWarning in cats


def test_python_callables_run_on_the_python_path(model):
    """A Python controller or tool force runs on the Python path as before; engine='compiled' names why not."""
    g = GravityCompensation(model)
    r = simulate(model, TH0, np.zeros(3), 0.02, 1e-3, tau=lambda t, th, dth: g(t, th, dth))
    assert r.path == "python" and "callable" in r.path_note
    r2 = simulate(model, TH0, np.zeros(3), 0.02, 1e-3, tau=g)
    assert r2.path == "compiled" and np.abs(r.theta - r2.theta).max() <= TOL
    with pytest.raises(ValueError, match="tool_force is a function"):
        simulate(model, TH0, np.zeros(3), 0.02, 1e-3, tool_force=lambda t, th, dth: np.zeros(3), engine="compiled")
    with pytest.raises(ValueError, match="engine must be one of"):
        simulate(model, TH0, np.zeros(3), 0.02, 1e-3, engine="fast")


def test_a_diverging_run_raises_alike(model):
    """A run that blows up raises SimulationDiverged with the same time on both paths."""
    from phantom_pin.errors import SimulationDiverged

    msgs = []
    for engine in ("compiled", "python"):
        with pytest.raises(SimulationDiverged) as e, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            simulate(model, TH0, np.zeros(3), 0.5, 1e-2, tau=wall_law(model, 1e7, 0.0), motor_limit=None,
                     zero_order_hold=True, stops=False, engine=engine)
        msgs.append(str(e.value))
    assert msgs[0] == msgs[1]


# -- the batch ----------------------------------------------------------------------------------------------------

def test_batch_runs_are_simulates_runs(model):
    """simulate_batch of plants with different wall stiffness, damping, delay and friction: each run equals
    simulate's (compiled) run, and its tool point is eq. (4) of its theta."""
    Ks, Bs, delays = [1000.0, 5000.0, 20000.0], [0.0, 5.0, 2.0], [0, 1, 2]
    frictions = ["smooth", True, False]

    def laws():
        return [ComputationDelay(wall_law(model, K, B), d, 1e-3) for K, B, d in zip(Ks, Bs, delays)]

    kw = dict(zero_order_hold=True, encoder=True, velocity_estimate="backward_difference", tool_force=[0, -2.0, 0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        b = simulate_batch(model, TH0, np.zeros(3), 0.2, 1e-3, tau=laws(), friction=frictions, **kw)
        singles = [simulate(model, TH0, np.zeros(3), 0.2, 1e-3, tau=law, friction=f, engine="python", **kw)
                   for law, f in zip(laws(), frictions)]
    assert len(b) == 3 and b.path == ("compiled",) * 3
    for i, r in enumerate(singles):
        assert np.abs(b.theta[i] - r.theta).max() <= TOL
        assert np.array_equal(b.saturated[i], r.saturated)
        assert np.allclose(b.tool_point[i], [model.fast.tool_point(x) for x in b.theta[i]], rtol=0, atol=1e-15)


def test_batch_bounds_and_bad_input(model):
    """The batch's size is bounded (MAX_BATCH_SAMPLES, checked before anything runs); mismatched per-run lengths,
    a shared stateful controller and bad arguments are clear errors; a diverged run is marked, not raised."""
    n_runs = MAX_BATCH_SAMPLES // 1001 + 1
    with pytest.raises(ValueError, match="MAX_BATCH_SAMPLES"):
        simulate_batch(model, np.tile(TH0, (n_runs, 1)), np.zeros(3), 1.0, 1e-3)
    with pytest.raises(ValueError, match="same length"):
        simulate_batch(model, np.tile(TH0, (2, 1)), np.zeros((3, 3)), 0.01, 1e-3)
    shared = ComputationDelay(GravityCompensation(model), 1, 1e-3)
    with pytest.raises(ValueError, match="one per run"):
        simulate_batch(model, np.tile(TH0, (2, 1)), np.zeros(3), 0.01, 1e-3, tau=shared, zero_order_hold=True)
    with pytest.raises(ValueError, match="share one ComputationDelay"):
        simulate_batch(model, np.tile(TH0, (2, 1)), np.zeros(3), 0.01, 1e-3, tau=[shared, shared],
                       zero_order_hold=True)
    with pytest.raises(ValueError, match="num_threads"):
        simulate_batch(model, TH0, np.zeros(3), 0.01, 1e-3, num_threads=0)
    with pytest.raises(ValueError, match="dt"):
        simulate_batch(model, TH0, np.zeros(3), 0.01, -1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        b = simulate_batch(model, TH0, np.zeros(3), 0.5, 1e-2, tau=[wall_law(model, 1e7, 0.0), None],
                           motor_limit=None, zero_order_hold=True, stops=False)
    assert b.diverged.tolist() == [True, False] and np.isfinite(b.diverged_at[0]) and np.isnan(b.diverged_at[1])


def test_stability_studies_give_the_same_answers(model):
    """zwidth and the grid of max_stable_stiffness, now one batch, give run_case's verdicts on the Python path
    (the studies as they were before the batch); a delay, stick-slip friction and the bisection included."""
    n = stab.wall_axis(model, TH0, UP).normal
    Ks, Bs = [2e3, 10e3, 30e3], [0.0, 5.0]
    stiction = Stiction.from_friction(model.friction_model, static_ratio=1.5)
    for cond in ({"delay": 0}, {"delay": 1, "friction": True}, {"friction": stiction}):
        z = stab.zwidth(model, TH0, n, Ks, Bs, **cond)
        ref = [[stab.run_case(model, TH0, n, K, B, engine="python", **cond).stable for B in Bs] for K in Ks]
        assert z.tolist() == ref
    scan = stab.stiffness_scan(model, TH0, n, delay=1)
    for K, v in [*zip(scan.grid[::6], scan.verdicts[::6]), *scan.bisection[:2]]:
        r = stab.run_case(model, TH0, n, float(K), 0.0, 1, engine="python")
        assert (v.stable, v.in_contact, v.diverged) == (r.stable, r.in_contact, r.diverged)
        # the saturated share: exact when stable; an unstable run's clip at a sample can flip on its amplified
        # round-off (one sample in 1001 measured): within 5 samples
        assert abs(v.saturated - r.saturated) <= (0.0 if r.stable else 5 / 1001)
        # the measures [m]: a stable case is the same run to round-off (1e-16 m measured; 1e-12 m is 1e-7 of the
        # 10 um threshold); an unstable one amplifies the round-off with its growing oscillation and its clips flip
        # (up to 2.5e-6 m measured on 16-33 mm swings after 1 s): bounded at 0.1 mm, under 1 % of the swing
        tol = 1e-12 if r.stable else 1e-4
        assert np.allclose(v[2:6], r[2:6], rtol=0, atol=tol, equal_nan=True)


def test_a_model_whose_backend_does_not_compile_runs_on_the_python_path(model, monkeypatch):
    """Without the compiled backend (numba missing, PHANTOM_PIN_KERNELS=numpy, a URDF the closed form cannot
    describe) "auto" runs the Python path and says why; "compiled" refuses with that reason; batches alike."""
    def refuse():
        raise ValueError("this model's backend does not compile: pinocchio (test)")

    expected = simulate(model, TH0, np.zeros(3), 0.05, 1e-3, tau=GravityCompensation(model), friction="smooth")
    assert expected.path == "compiled"
    monkeypatch.setattr(model.backend, "compiled_constants", refuse)
    r = simulate(model, TH0, np.zeros(3), 0.05, 1e-3, tau=GravityCompensation(model), friction="smooth")
    assert r.path == "python" and "does not compile" in r.path_note
    assert np.abs(r.theta - expected.theta).max() <= TOL
    with pytest.raises(ValueError, match="engine='compiled' cannot run this simulation: this model's backend"):
        simulate(model, TH0, np.zeros(3), 0.05, 1e-3, tau=GravityCompensation(model), engine="compiled")
    b = simulate_batch(model, np.tile(TH0, (2, 1)), np.zeros(3), 0.05, 1e-3, tau=GravityCompensation(model),
                       friction="smooth")
    assert b.path == ("python", "python") and np.abs(b.theta[0] - expected.theta).max() <= TOL

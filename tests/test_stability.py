"""The largest stable wall (phantom_pin.stability) against independent derivations (phantom_pin.stability_theory).

- the exact z-domain limit of the linearised plant, two ways (modal discretisation of the 3-DOF plant; the 1-DOF
  characteristic polynomial under the Schur-Cohn/Jury test; at d = 0, B = 0 a closed form), and a third: the full
  6-state plant discretised by scipy's matrix exponential;
- the simulation (RK4, nonlinear plant, one-sided wall, saturation) against it where the linearisation holds: no
  impact, a push small enough for the smooth friction's linear zone, the encoder off;
- the monotonicity of the verdict in K between the grid points the bisection works in;
- Colgate and Schenkel's theorem form against its published corollaries; the Schur-Cohn test against roots.

CI budget: about 60 simulated cases (1 s each at 1 kHz). The big tables are scripts/stability_study.py's.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from phantom_description.errors import ArgumentError, ArgumentTypeError
from phantom_pin import stability as stab
from phantom_pin import stability_theory as th
from phantom_pin.control import ComputationDelay, GravityCompensation, Spring
from phantom_pin.friction import Stiction
from phantom_pin.simulation import simulate

ZERO = np.zeros(3)


def joint_direction(model, theta, i):
    _, J = model.fast.tool_point_jacobian(np.asarray(theta, dtype=float))
    return J[:, i] / np.linalg.norm(J[:, i])


# -- the theory, independently ---------------------------------------------------------------------------------------

def test_z_domain_limit_three_ways(model):
    """At theta = 0 each joint's direction is exactly one DOF (M diagonal, J_p's columns orthogonal), so the modal
    3-DOF limit must equal the 1-DOF polynomial's Jury limit (both bisected to 1e-9; tolerance 1e-7) and, at
    d = 0, B = 0, the closed form b a (1 - E) / (1 - E - a T E). Measured: 65.19, 22.33, 37.62 kN/m (smooth
    friction's linear zone, d = 0); one sample of delay: 22.28, 7.57, 12.87 kN/m."""
    M = model.fast.mass_matrix(ZERO)
    _, J = model.fast.tool_point_jacobian(ZERO)
    assert np.allclose(M - np.diag(np.diag(M)), 0.0, atol=1e-15) and np.allclose(J.T @ J - np.diag(np.diag(J.T @ J)), 0.0, atol=1e-15)
    D = th.linear_damping(model, "smooth")
    for i in range(3):
        n = joint_direction(model, ZERO, i)
        r2 = float(J[:, i] @ J[:, i])
        m, b = M[i, i] / r2, D[i] / r2
        axis = th.wall_axis(model, ZERO, n)
        assert axis.mass == pytest.approx(m, rel=1e-12)
        for d in (0, 1, 2):
            for B in (0.0, 10.0):
                kz = th.z_domain_limit(model, ZERO, n, damping=B, delay=d)
                k1 = th.one_dof_limit(m, b, damping=B, delay=d)
                assert kz == pytest.approx(k1, rel=1e-7), (i, d, B)
        assert th.z_domain_limit(model, ZERO, n) == pytest.approx(th.one_dof_limit_closed_form(m, b), rel=1e-7)
        # no friction and no wall damping: the zero-order hold destabilises every spring
        assert th.z_domain_limit(model, ZERO, n, friction=False) == 0.0
        assert th.one_dof_limit(m, 0.0) == 0.0


def test_closed_form_tends_to_colgates_form():
    """K_z = b a (1 - E) / (1 - E - a T E) -> 2 b / T as a T -> 0 (first correction: a factor 1 + a T / 6,
    from the series of the two exponentials), and at the old wall_study pose (m = 0.0663 kg, b = 26.44 N s/m:
    a T = 0.40) it is 56.6 kN/m, 7 % above 2 b / T = 52.9 kN/m."""
    T = 1e-3
    for aT in (1e-4, 1e-3, 1e-2):
        m, b = 0.07, 0.07 * aT / T
        assert th.one_dof_limit_closed_form(m, b, T) / (2 * b / T) == pytest.approx(1 + aT / 6, rel=aT**2)
    assert th.one_dof_limit_closed_form(0.0663428, 26.4373, T) == pytest.approx(56.6e3, rel=1e-3)


def _full_state_loop(M, D, a, K, B, d, T=1e-3):
    """The closed loop of M dtheta'' + D dtheta' = a f with the full 6-state plant discretised by scipy's expm."""
    Ac = np.zeros((6, 6))
    Ac[:3, 3:] = np.eye(3)
    Ac[3:, 3:] = -np.linalg.solve(M, np.diag(D))
    Bc = np.concatenate([np.zeros(3), np.linalg.solve(M, a)])
    aug = np.zeros((7, 7))
    aug[:6, :6], aug[:6, 6] = Ac * T, Bc * T
    E = scipy.linalg.expm(aug)
    Phi, Gam = E[:6, :6], E[:6, 6]
    Cx = np.concatenate([-a, np.zeros(3)])  # x = -a^T dtheta
    n_s = 6 + d + 1
    A = np.zeros((n_s, n_s))
    x_now = np.concatenate([Cx, np.zeros(d + 1)]) if d == 0 else np.eye(n_s)[6 + d - 1]
    F = (K + B / T) * x_now - (B / T) * np.eye(n_s)[6 + d]
    A[:6, :6] = Phi
    A[:6] += np.outer(Gam, F)
    A[6, :6] = Cx
    for j in range(1, d + 1):
        A[6 + j, 6 + j - 1] = 1.0
    return A


def _moving_eigenvalues(loop, K):
    """The closed-loop eigenvalues that move with K (the fixed ones, the same at K and 1.1 K, are the modes the
    wall cannot see or act on: the tool sliding along it, unused memory)."""
    ev, ev2 = np.linalg.eigvals(loop(K)), np.linalg.eigvals(loop(1.1 * K))
    return np.sort_complex(np.array([z for z in ev if np.min(np.abs(ev2 - z)) > 1e-9]))


def test_modal_loop_against_the_full_state_matrix_exponential(model):
    """A pose where the wall couples the joints (theta = (0, -0.3, 0.4), normal along theta2's column, not
    orthogonal to theta3's there): the eigenvalues of the minimal modal closed loop that move with K must equal
    those of the full 6-state plant M dtheta'' + D dtheta' = a f discretised by scipy.linalg.expm (zero-order hold
    of the augmented matrix), with the same delay line and backward difference, to 1e-9; the full loop's other
    eigenvalues stay where they are (z = 1: the tool's positions along the wall; theta1's velocity mode, which the
    wall does not see). Its z-domain limit there: 20.06 kN/m (d = 0), 6.45 kN/m (d = 1)."""
    theta = np.array([0.0, -0.3, 0.4])
    n = joint_direction(model, theta, 1)
    axis = th.wall_axis(model, theta, n)
    D = th.linear_damping(model, "smooth")
    _, J = model.fast.tool_point_jacobian(theta)
    assert abs(J[:, 1] @ J[:, 2]) > 0.1 * np.linalg.norm(J[:, 1]) * np.linalg.norm(J[:, 2])
    for K, B, d in ((15e3, 0.0, 0), (6e3, 5.0, 1), (3e3, 0.0, 2)):
        full = _moving_eigenvalues(lambda k: _full_state_loop(axis.mass_matrix, D, axis.lever, k, B, d), K)
        modal = _moving_eigenvalues(lambda k: th.closed_loop_matrix(axis, D, k, B, 1e-3, d), K)
        assert full.shape == modal.shape and np.max(np.abs(full - modal)) < 1e-9, (K, B, d)
        fixed = [z for z in np.linalg.eigvals(_full_state_loop(axis.mass_matrix, D, axis.lever, K, B, d))
                 if np.min(np.abs(full - z)) > 1e-9]
        assert sum(abs(z - 1.0) < 1e-9 for z in fixed) == 2  # two positions along the wall
    assert th.z_domain_limit(model, theta, n) == pytest.approx(20.06e3, rel=1e-3)


def test_schur_cohn_against_roots():
    """schur_stable (Jury's table) agrees with numpy's roots on 2000 random real polynomials of degree 1-6
    (those with a root within 1e-6 of the unit circle are skipped: either answer is right there)."""
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(2000):
        c = rng.normal(size=rng.integers(2, 8)) * rng.choice([0.3, 1.0, 3.0])
        r = np.max(np.abs(np.roots(c)))
        if abs(r - 1.0) < 1e-6:
            continue
        assert th.schur_stable(c) == (r < 1.0), c
        checked += 1
    assert checked > 1900


def test_colgate_theorem_form_gives_its_corollaries():
    """The theorem form evaluated numerically must give b > K T / 2 + |B| at d = 0 (Colgate and Schenkel's wall
    corollary) and b > (2 d + 1) K T / 2 with B = 0 (the delayed form of one secondary source); b <= |B| or b <= 0:
    no wall is passive (Table 2's viscous friction is negative)."""
    T = 1e-3
    for b, B in ((1.0, 0.0), (26.4, 10.0), (5.0, 4.9)):
        assert th.colgate_schenkel_limit(b, T, B, 0) == pytest.approx(2 * (b - B) / T, rel=1e-9)
    for d in (1, 2, 3):
        assert th.colgate_schenkel_limit(26.4, T, 0.0, d) == pytest.approx(2 * 26.4 / ((2 * d + 1) * T), rel=1e-6)
    assert th.colgate_schenkel_limit(5.0, T, 5.0, 0) == 0.0
    assert th.colgate_schenkel_limit(-0.1, T) == 0.0
    assert th.abbott_okamura_limit(0.0, T, 0.3, 25e-6) == 0.0  # with b = 0 Abbott-Okamura admit no wall


# -- the simulation against the theory -------------------------------------------------------------------------------

#: Where the linearisation holds: no impact, a 0.02 N push (the oscillation's joint speeds stay below a tenth of the
#: tanh's 0.05 rad/s scale), the encoder off.
LINEAR = dict(impact_speed=0.0, push_force=0.02, encoder=False)


def test_max_stable_stiffness_equals_the_z_domain_limit_where_the_linearisation_holds(model):
    """theta = 0 along theta1's direction, smooth friction, one sample of delay: the simulated limit (grid and
    bisection to 2 %) must lie within 3 % of the exact z-domain limit 22.28 kN/m. Why 3 %: the verdict follows the
    spectral radius rho (measured: stable at rho = 0.9986, unstable at 1.0014, 1 % either side of the limit) up
    to the 2 % bisection, and the RK4 plant (one step per sample, w h = 0.54) damps by (w h)^6 / 144 per step,
    0.02 % of the friction's. Measured: 22.22 kN/m (0.997)."""
    n = joint_direction(model, ZERO, 0)
    kz = th.z_domain_limit(model, ZERO, n, delay=1)
    scan = stab.stiffness_scan(model, ZERO, n, delay=1, **LINEAR)
    print(f"\n  simulated {scan.limit / 1e3:.2f} kN/m (bracket {scan.bracket}), z-domain {kz / 1e3:.2f} kN/m, "
          f"grid {''.join('S' if s else '-' for s in scan.stable)}")
    assert 0.97 * kz <= scan.limit <= 1.03 * kz
    assert scan.bracket[1] / scan.bracket[0] <= 1.0 + stab.BISECTION_TOLERANCE
    ok = scan.stable
    below = ok[int(np.argmax(ok)):int(np.flatnonzero(scan.grid <= scan.limit)[-1]) + 1]
    assert below.all()  # one stable interval of the grid below the limit (no unstable island the bisection skips)


@pytest.mark.parametrize("theta, joint, friction, damping, delay", [
    ((0.0, 0.0, 0.0), 2, "smooth", 0.0, 0), ((0.0, 0.0, 0.0), 0, False, 20.0, 0), ((0.0, 0.0, 0.0), 1, "smooth", 0.0, 2),
    ((0.0, -0.3, 0.4), 1, "smooth", 0.0, 0)])
def test_verdict_flips_at_the_z_domain_limit(model, theta, joint, friction, damping, delay):
    """Stable at 0.97 x the z-domain limit, unstable at 1.03 x: theta3's direction (smooth friction), theta1's with
    no friction but a wall damper of 20 N s/m (the only damping), theta2's with two samples of delay, and theta2's at
    a pose where the wall couples theta2 and theta3 (the modal theory's coupled case)."""
    n = joint_direction(model, theta, joint)
    kz = th.z_domain_limit(model, theta, n, damping=damping, delay=delay, friction=friction)
    args = dict(delay=delay, friction=friction, encoder=False, push_force=0.02, impact_speed=0.0)
    assert stab.run_case(model, theta, n, 0.97 * kz, damping, **args).stable
    assert not stab.run_case(model, theta, n, 1.03 * kz, damping, **args).stable


def test_realistic_contact_and_monotone_verdicts(model):
    """The default set-up (0.1 m/s impact, 2 N push, smooth friction, encoder on, no delay) at theta = 0 along
    theta1's direction: the limit is 7.19 kN/m, 9 x below the small-signal z-domain limit (65.2 kN/m); the
    energy balance (stability_theory, 5.91 kN/m) predicts it to 20 %. The verdict is monotone where the bisection
    relies on it: at 7 stiffnesses spread over the bracketing grid interval it is stable then unstable, once."""
    n = joint_direction(model, ZERO, 0)
    scan = stab.stiffness_scan(model, ZERO, n)
    kz = th.z_domain_limit(model, ZERO, n)
    ke = th.energy_balance_limit(model, ZERO, n)
    print(f"\n  simulated {scan.limit / 1e3:.2f} kN/m, energy balance {ke / 1e3:.2f}, z-domain {kz / 1e3:.1f}; "
          f"grid {''.join('S' if s else '-' for s in scan.stable)}")
    assert scan.limit < kz / 5
    assert 0.75 < ke / scan.limit < 1.25
    g = scan.grid
    i = int(np.flatnonzero(g <= scan.limit)[-1])
    inside = np.geomspace(g[i], g[i + 1], 9)[1:-1]
    verdicts = [stab.run_case(model, ZERO, n, float(K)).stable for K in inside]
    flips = sum(a != b for a, b in zip([True] + verdicts, verdicts + [False]))
    assert flips == 1, verdicts
    assert all(v.stable == (K <= scan.limit) for K, v in scan.bisection)


def test_no_friction_renders_no_wall(model):
    """Without friction and without wall damping nothing dissipates and the zero-order hold feeds every spring:
    a 1 kN/m wall is unstable (Colgate's and the z-domain's 0)."""
    n = joint_direction(model, ZERO, 0)
    v = stab.run_case(model, ZERO, n, 1000.0, friction=False)
    assert not v.stable and v.peak_to_peak > 1e-3


def test_semi_implicit_euler_hides_the_hold_lag(model):
    """Stick-slip friction (breakaway 1.5 x Coulomb) at theta = 0 along theta1's direction, default impact: a
    20 kN/m wall, above the limit (7.3 kN/m), is unstable on the Moreau-midpoint plant (the default) as on the
    smooth RK4 plant, but looks stable on a semi-implicit Euler plant with one step per sample, which applies the
    held torque half a step early (phantom_pin.simulation; its limit there: 100 kN/m, docs/control.md)."""
    n = joint_direction(model, ZERO, 0)
    st = Stiction.from_friction(model.friction_model, 1.5)
    assert not stab.run_case(model, ZERO, n, 20e3, friction=st).stable
    assert not stab.run_case(model, ZERO, n, 20e3).stable
    assert stab.run_case(model, ZERO, n, 20e3, friction=st, method="semi_implicit_euler", substeps=1).stable


# -- the pieces ------------------------------------------------------------------------------------------------------

def test_criterion_on_records():
    """Settled (below 10 um), decaying (tail below half of 0.4-0.6 s), sustained, and leaving the wall."""
    t = np.linspace(0.0, 1.0, 1001)
    decaying = 1e-3 + 1e-4 * np.exp(-5 * t) * np.sin(300 * t)
    assert stab.criterion(t, decaying).stable
    sustained = 1e-3 + 1e-4 * np.sin(300 * t)
    v = stab.criterion(t, sustained)
    assert not v.stable and v.in_contact and v.peak_to_peak == pytest.approx(2e-4, rel=1e-3)
    small = 1e-3 + 4e-6 * np.sin(300 * t)
    assert stab.criterion(t, small).stable
    bouncing = 2e-5 + 2e-4 * np.exp(-2 * t) * np.sin(300 * t)  # decays (ratio 0.45), but leaves the wall in the tail
    assert not stab.criterion(t, bouncing).stable
    with pytest.raises(ArgumentError):
        stab.criterion(t[:500], decaying[:500])


def test_computation_delay_in_the_plant(model):
    """With ComputationDelay(law, 2, dt) under the zero-order hold the torque applied over [t_k, t_k+1) is the law
    of what the controller saw at t_{k-2} (the plant's record, recomputed independently), and the first command
    before that; called off the grid or out of order it refuses."""
    theta0 = np.array([0.1, 0.2, 0.3])
    law = GravityCompensation(model) + Spring(model, model.tool_point(theta0) + [0.005, 0.0, 0.0], 300.0, 2.0)
    for engine in ("python", "compiled"):
        delayed = ComputationDelay(law, 2, 1e-3)
        r = simulate(model, theta0, [0.05, 0.0, 0.0], 0.05, 1e-3, tau=delayed, zero_order_hold=True,
                     velocity_estimate="backward_difference", encoder=True, engine=engine)
        assert not r.saturated.any() and r.path == engine
        direct = np.array([law(t, a, b) for t, a, b in zip(r.times, r.theta_measured, r.dtheta_measured)])
        # the Python path calls the law itself: bit for bit; the compiled plant computes J_p^T F with its own
        # sums (not numpy's): the same to rounding of the 0.4 N m torques (1e-15 N m, ~5 ulp)
        tol = 0.0 if engine == "python" else 1e-15
        assert np.allclose(r.tau_command[2:], direct[:-2], rtol=0, atol=tol)
        assert np.allclose(r.tau_command[:2], direct[[0, 0]], rtol=0, atol=tol)
        with pytest.raises(ValueError, match="sampled"):
            delayed(0.0005, np.zeros(3), np.zeros(3))
        delayed(0.0, np.zeros(3), np.zeros(3))
        with pytest.raises(ValueError, match="in order"):
            delayed(0.002, np.zeros(3), np.zeros(3))


def test_zwidth_is_the_criterion_on_a_grid(model):
    """zwidth's array is (len(stiffness), len(damping)) and equals run_case's verdicts; wall damping helps here:
    the 10 kN/m wall that the default impact destabilises is rendered with 5 N s/m."""
    n = joint_direction(model, ZERO, 0)
    K, B = [2e3, 10e3], [0.0, 5.0]
    z = stab.zwidth(model, ZERO, n, K, B, delay=0)
    assert z.shape == (2, 2) and z.dtype == bool
    assert z[0, 0] and z[0, 1] and not z[1, 0] and z[1, 1]
    assert z[1, 1] == stab.run_case(model, ZERO, n, 10e3, 5.0).stable


def test_bad_input_is_refused_before_simulating(model):
    n = joint_direction(model, ZERO, 0)
    for kw, err in ((dict(push_force=0.0), ArgumentError), (dict(delay=1.5), ArgumentTypeError),
                    (dict(delay=-1), ArgumentError), (dict(friction="dry"), ValueError),
                    (dict(dt=3e-3), ArgumentError), (dict(impact_speed=-0.1), ArgumentError),
                    (dict(encoder="yes"), ArgumentTypeError)):
        with pytest.raises(err):
            stab.max_stable_stiffness(model, ZERO, n, **kw)
    with pytest.raises(ArgumentError, match="unit vector"):
        stab.max_stable_stiffness(model, ZERO, 2 * n)
    with pytest.raises(TypeError, match="unknown condition"):
        stab.zwidth(model, ZERO, n, [1e3], [0.0], hand_speed=3.0)
    with pytest.raises(ArgumentError):
        stab.zwidth(model, ZERO, n, [], [0.0])
    with pytest.raises(ArgumentError, match="Coulomb"):
        th.z_domain_limit(model, ZERO, n, friction=Stiction.from_friction(model.friction_model))
    assert math.isfinite(th.energy_balance_limit(model, ZERO, n, friction=Stiction.from_friction(model.friction_model)))

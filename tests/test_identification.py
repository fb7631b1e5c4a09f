"""Identification on data with a known truth, and its pieces checked independently.

The truth: a perturbed, physically consistent device (phantom_pin.identification.synthetic), simulated by
Pinocchio on its own URDF with smooth friction and a sampled controller, angles quantised like the encoders,
torques with noise of 0.5 % of the continuous torque. The fit uses the closed-form regressor with sgn friction.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from phantom_description.actuation import load_actuation
from phantom_description.limits import within_limits
from phantom_pin import closed_form as cf
from phantom_pin.base_parameters import BASE_MATRIX, BASE_NAMES, TABLE2_BASE, base_regressor
from phantom_pin.identification import (
    IdentificationDataError,
    IdentificationError,
    design_excitation,
    filtering,
    identify,
    prediction_error,
    synthetic,
)
from phantom_pin.identification.files import identified_data, load_identification_csv, load_params, write_params

ROOT = Path(__file__).resolve().parents[1]
RATE = 1000.0
DELAY = 0.5 / RATE  # zero-order hold: tau_k acts over [t_k, t_k + h)


@pytest.fixture(scope="module")
def run():
    design = design_excitation(period=4.0, harmonics=8, starts=1, seed=0)
    device = synthetic.perturbed_device(seed=0)
    meas = synthetic.measure(device, design.excitation, periods=4, rate=RATE, seed=1)
    held = design_excitation(period=3.0, harmonics=6, starts=1, seed=7)
    meas_held = synthetic.measure(device, held.excitation, periods=1, rate=RATE, seed=5)
    result = identify(meas.times, meas.theta, meas.tau, torque_delay=DELAY)
    return design, device, meas, meas_held, result


def test_excitation_respects_every_limit(run, data):
    design = run[0]
    exc = design.excitation
    t = np.linspace(0.0, exc.period, 20001)  # 5 us steps: 17 x finer than the design's check grid
    th, dth, ddth = exc(t)
    assert np.all(within_limits(th, data.theta_limits, data.parallelogram_limits, tol=0.0))
    assert np.all(np.abs(dth) <= design.speed_limit)
    tau = cf.inverse_dynamics(th, dth, ddth)  # Table 2, the design's prior
    assert np.all(np.abs(tau) <= load_actuation(data).torque_limit("continuous"))  # ratio x motor torque
    # periodic, and at rest at t = 0 (so periods join without a jump)
    np.testing.assert_allclose(exc(np.array([exc.period]))[0][0], exc.offset, atol=1e-12)
    np.testing.assert_allclose(exc(np.array([0.0]))[1][0], 0.0, atol=1e-12)
    np.testing.assert_allclose(exc(np.array([0.0]))[2][0], 0.0, atol=1e-12)
    # derivatives: central differences of theta (error (w h)^2 / 6 < 1e-6 relative at 2 Hz, h = 5 us)
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(th, h, axis=0)[1:-1], dth[1:-1], atol=1e-6 * np.abs(dth).max())
    np.testing.assert_allclose(np.gradient(dth, h, axis=0)[1:-1], ddth[1:-1], atol=1e-6 * np.abs(ddth).max())
    # the reported condition number is that of the column-scaled base regressor over the design grid
    tg = np.arange(design.grid) * exc.period / design.grid
    W = base_regressor(*exc(tg)).reshape(-1, 14)
    s = np.linalg.svd(W / np.linalg.norm(W, axis=0), compute_uv=False)
    assert design.condition_number == pytest.approx(s[0] / s[-1], rel=1e-9)
    assert design.condition_number < 10.0


def test_the_documented_condition_numbers_are_the_designs(run):
    """README and docs/identification.md quote the condition number this call reaches: 3.47, or 2.82 with one BLAS
    thread (SLSQP's path follows the rounding of the linear algebra); the README gives the range of the two."""
    reached = run[0].condition_number
    docs = (ROOT / "docs" / "identification.md").read_text()
    quoted = [float(re.search(r"Reached: condition number (\d\.\d\d)", docs).group(1)),
              float(re.search(r"the same call reaches (\d\.\d\d)", docs).group(1))]
    assert min(abs(reached - q) for q in quoted) < 0.005, (reached, quoted)  # one of the two, to the quoted digits
    lo, hi = map(float, re.search(r"design_excitation\(period=4\.0, harmonics=8, starts=1\).*condition number "
                                  r"(\d\.\d)-(\d\.\d)", (ROOT / "README.md").read_text()).groups())
    assert lo - 0.05 <= min(quoted) and max(quoted) <= hi + 0.05, (lo, hi, quoted)  # the range rounds both


def test_recovers_the_perturbed_device(run):
    _, device, _, _, r = run
    err = np.abs(r.base - device.base) / np.abs(device.base)
    # the device differs from Table 2 (else recovering it would prove nothing): Table 2 would fail both criteria
    off = np.abs(TABLE2_BASE - device.base) / np.abs(device.base)
    assert np.max(off) > 0.2 and np.any(off[r.well_excited] > 0.01) and np.sum(off > 0.01) >= 10, off
    assert r.precise.sum() >= 6, r.table()
    assert np.all(err[r.precise] < 0.01), dict(zip(BASE_NAMES, err))
    # the excitation criterion is quiet on the designed run: no column is nearly a combination of the others
    assert np.all(r.well_excited) and r.vif.max() < 10.0, r.table()
    assert np.all(err < 0.20), dict(zip(BASE_NAMES, err))
    # errors are consistent with the reported standard deviations (no hidden bias beyond 4 sigma)
    assert np.all(np.abs(r.base - device.base) < 4.0 * r.std + 1e-3 * np.abs(device.base)), r.table()
    assert 2.0 < r.bandwidth < 2.5  # the design's highest harmonic is 8 / 4 s = 2 Hz
    assert r.cutoff == pytest.approx(filtering.CUTOFF_FACTOR * r.bandwidth)


def test_held_out_prediction(run):
    _, device, _, held, r = run
    e = prediction_error(r, held.times, held.theta, held.tau, torque_delay=DELAY, min_speed=0.2)
    assert e["relative_rms"] < 0.02, e
    # through velocity reversals the model's sgn(dtheta) differs from the plant's smooth friction: there the
    # identified model is as good as the truth's own parameters in the same model structure, not better
    import dataclasses

    truth = dataclasses.replace(r, base=device.base)
    e_all = prediction_error(r, held.times, held.theta, held.tau, torque_delay=DELAY)
    e_truth = prediction_error(truth, held.times, held.theta, held.tau, torque_delay=DELAY)
    assert e_all["relative_rms"] < 1.05 * e_truth["relative_rms"]


def test_pi_reproduces_the_fit(run):
    r = run[4]
    rng = np.random.default_rng(3)
    th, dth, ddth = rng.uniform(-1, 1, (3, 100, 3))
    np.testing.assert_allclose(cf.regressor(th, dth, ddth) @ r.pi, base_regressor(th, dth, ddth) @ r.base,
                               rtol=0, atol=1e-14)
    np.testing.assert_allclose(r.predict(th, dth, ddth), cf.inverse_dynamics(th, dth, ddth, r.pi), atol=1e-14)
    # the unidentifiable part is Table 2's: pi - PI lies in the row space of K (orthogonal to its null space)
    null = np.linalg.svd(BASE_MATRIX)[2][14:]
    np.testing.assert_allclose(null @ (r.pi - cf.PI), 0.0, atol=1e-15)


def test_ordinary_least_squares_agrees(run):
    _, device, meas, _, r = run
    ols = identify(meas.times, meas.theta, meas.tau, method="ols", torque_delay=DELAY)
    assert np.all(np.abs(ols.base - r.base) < 3.0 * np.hypot(ols.std, r.std))
    np.testing.assert_array_equal(ols.weights, 1.0)


def test_consistent_fit_gives_physical_bodies_and_a_urdf(run, data, tmp_path):
    from phantom_description.inertia import pi_segments
    from phantom_description.urdf_writer import generate_urdf
    from phantom_pin.model import load

    _, device, meas, _, r = run
    c = identify(meas.times, meas.theta, meas.tau, method="consistent", torque_delay=DELAY)
    for body in c.bodies.values():
        body.check_physical()
    # the WLS estimate is realisable (the truth is), so the consistent fit stays within its noise
    assert np.all(np.abs(c.base - r.base) < 0.05 * r.std + 1e-12), np.abs(c.base - r.base) / r.std
    np.testing.assert_allclose(c.pi[:12], pi_segments(c.bodies, data.lengths(), data.g), rtol=1e-12)
    assert np.all(c.pi[12:] >= 0.0)
    # its URDF through the one generator: Pinocchio (RNEA on the bodies) agrees with the closed form of c.pi
    path = tmp_path / "identified.urdf"
    ident = identified_data(c.bodies, c.pi[12:], data)
    path.write_text(generate_urdf(ident, inertials_note="test"))
    model = load(path, limits="ignore", data=ident)
    rng = np.random.default_rng(4)
    for _ in range(20):
        th = rng.uniform(data.theta_limits[:, 0], data.theta_limits[:, 1])
        dth, ddth = rng.normal(size=(2, 3))
        pi_rigid = np.concatenate([c.pi[:12], np.zeros(6)])
        np.testing.assert_allclose(model.inverse_dynamics(th, dth, ddth, friction=False),
                                   cf.inverse_dynamics(th, dth, ddth, pi_rigid), atol=1e-12)


def test_filtering_bandwidth_and_zero_phase():
    t = np.arange(0, 8, 1e-3)
    f = np.array([0.5, 1.25, 3.0])
    x = np.sum(0.2 / f * np.sin(2 * np.pi * f * t[:, None]), axis=1)
    theta = np.stack([x, 0.5 * x, -x], axis=1)
    q = load_actuation().encoder_quantum
    band = filtering.bandwidth(np.round(theta / q) * q, 1000.0)
    assert 3.0 <= band < 3.3  # the highest component, to the periodogram's resolution (0.125 Hz)
    # a joint at rest whose encoder flickers by one count does not widen the band
    still = theta.copy()
    still[:, 2] = q[2] * np.random.default_rng(0).integers(0, 2, t.size)
    assert 3.0 <= filtering.bandwidth(np.round(still / q) * q, 1000.0) < 3.3
    y = filtering.zero_phase(theta, 30.0, 1000.0)
    mid = slice(1000, -1000)
    np.testing.assert_allclose(y[mid], theta[mid], atol=1e-6)  # no delay, gain 1 - 1e-8 at 3 Hz


def _static(n=20000):
    t = np.arange(n) / RATE
    theta = np.tile([0.0, 0.2, 0.1], (n, 1))
    return t, theta, cf.inverse_dynamics(theta, 0 * theta, 0 * theta)


def test_bad_data_is_named():
    t, th, tau = _static()
    with pytest.raises(IdentificationDataError, match="theta must have shape"):
        identify(t, th[:, :2], tau)
    bad = th.copy()
    bad[7, 1] = np.nan
    with pytest.raises(IdentificationDataError, match="theta: sample 7 is not finite"):
        identify(t, bad, tau)
    t2 = t.copy()
    t2[10] = t2[9]
    with pytest.raises(IdentificationDataError, match="strictly increasing: sample 10"):
        identify(t2, th, tau)
    with pytest.raises(IdentificationError, match="too poorly excited: the angles do not move"):
        identify(t, th, tau)  # at rest: no dynamics at all
    # one joint swinging alone: the other joints' parameters are not determined
    tt = np.arange(20000) / RATE
    th1 = np.tile([0.0, 0.2, 0.1], (tt.size, 1))
    th1[:, 0] = 0.5 * np.sin(2 * np.pi * tt)
    dth1 = np.zeros_like(th1)
    dth1[:, 0] = np.pi * np.cos(2 * np.pi * tt)
    ddth1 = np.zeros_like(th1)
    ddth1[:, 0] = -2 * np.pi**2 * np.sin(2 * np.pi * tt)
    tau1 = cf.inverse_dynamics(th1, dth1, ddth1)
    with pytest.raises(IdentificationError, match=r"too poorly excited: \[\d+, 0, 0\] usable equations"):
        identify(tt, th1, tau1)
    # all joints on one sine, in phase: every column is excited, but poorly apart (condition number ~48)
    w = np.pi
    th3 = np.array([0.0, 0.2, 0.1]) + 0.3 * np.sin(w * tt)[:, None] * np.ones(3)
    dth3 = 0.3 * w * np.cos(w * tt)[:, None] * np.ones(3)
    ddth3 = -0.3 * w**2 * np.sin(w * tt)[:, None] * np.ones(3)
    with pytest.raises(IdentificationError, match=r"condition number 4\d\.\d \(at most 20 allowed\)"):
        identify(tt, th3, cf.inverse_dynamics(th3, dth3, ddth3), max_condition=20)
    with pytest.raises(IdentificationDataError, match="too short: 400 samples; need at least 500"):
        identify(tt[:400], th1[:400], tau1[:400])
    with pytest.raises(IdentificationDataError, match=r"too short: 2000 samples \(2 s\) leave \d+ sample"):
        identify(tt[:2000], th1[:2000], tau1[:2000])  # 2 s of a 1 Hz swing: the filters' ends take most of it
    from phantom_pin.identification.estimation import MAX_SAMPLES

    big = np.zeros((MAX_SAMPLES + 1, 3))
    with pytest.raises(IdentificationDataError, match="too long"):
        identify(np.arange(MAX_SAMPLES + 1) * 1e-3, big, big)
    with pytest.raises(ValueError, match="method must be one of"):
        identify(t, th, tau, method="magic")


def test_csv_format_currents_and_cli(run, data, tmp_path):
    _, _, meas, _, r = run
    n = 6000
    header = "time,theta1,theta2,theta3,tau1,tau2,tau3"
    rows = np.column_stack([meas.times[:n], meas.theta[:n], meas.tau[:n]])
    p = tmp_path / "data.csv"
    np.savetxt(p, rows, delimiter=",", header=header, comments="", fmt="%.17g")
    t, th, tau = load_identification_csv(p)
    np.testing.assert_array_equal(tau, meas.tau[:n])
    # currents instead of torques: tau = ratio x kt x current
    pc = tmp_path / "currents.csv"
    cur = meas.tau[:n] / (data.transmission_ratio * data.motor()["torque_constant"])  # independent of actuation
    np.savetxt(pc, np.column_stack([meas.times[:n], meas.theta[:n], cur]), delimiter=",",
               header="time,theta1,theta2,theta3,current1,current2,current3", comments="", fmt="%.17g")
    np.testing.assert_allclose(load_identification_csv(pc)[2], meas.tau[:n], rtol=1e-14)
    # bad files name the problem
    (tmp_path / "cols.csv").write_text("time,theta1,theta2,tau1,tau2,tau3\n0,0,0,0,0,0\n")
    with pytest.raises(IdentificationDataError, match="missing column.*theta3"):
        load_identification_csv(tmp_path / "cols.csv")
    (tmp_path / "nan.csv").write_text(header + "\n0,0,0,0,0,0,0\n0.001,0,nan,0,0,0,0\n0.002,0,0,0,0,0,0\n")
    with pytest.raises(IdentificationDataError, match="line 3: theta2 not finite"):
        load_identification_csv(tmp_path / "nan.csv")
    (tmp_path / "time.csv").write_text(header + "\n0,0,0,0,0,0,0\n0.002,0,0,0,0,0,0\n0.001,0,0,0,0,0,0\n")
    with pytest.raises(IdentificationDataError, match="not strictly increasing"):
        load_identification_csv(tmp_path / "time.csv")
    (tmp_path / "bin.csv").write_bytes(header.encode() + b"\n\0\1\2")
    with pytest.raises(IdentificationDataError, match="binary data"):
        load_identification_csv(tmp_path / "bin.csv")
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + p.read_bytes())  # as spreadsheet programs write it
    np.testing.assert_array_equal(load_identification_csv(bom)[1], meas.theta[:n])
        # params.toml round trip
    out = write_params(tmp_path / "params.toml", r, source="test")
    back = load_params(out)
    np.testing.assert_array_equal(back["base"], r.base)
    np.testing.assert_array_equal(back["pi"], r.pi)
    # the command line: bad data exit 2 with one line naming the problem
    cli = [sys.executable, "-m", "phantom_pin.cli"]
    proc = subprocess.run(cli + ["identify", str(tmp_path / "cols.csv"), "--out", str(tmp_path / "x.toml")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "missing column(s) theta3" in proc.stderr
    assert not (tmp_path / "x.toml").exists()
    short = tmp_path / "short.csv"
    np.savetxt(short, rows[:100], delimiter=",", header=header, comments="", fmt="%.17g")
    proc = subprocess.run(cli + ["identify", str(short), "--out", str(tmp_path / "x.toml")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "too short" in proc.stderr, proc.stderr


def test_command_line_names_the_imprecise_and_the_poorly_excited_parameters(run):
    """identify's summary lines: the excitation line names the parameters whose variance inflation factor is above
    the threshold (none on the designed run), the precision line those whose relative std is above 0.2 %."""
    from phantom_pin.base_parameters import BASE_NAMES
    from phantom_pin.identification.cli import excitation_summary, precision_summary
    from phantom_pin.identification.estimation import DEFAULT_PRECISE_RSD

    r = run[4]
    assert excitation_summary(r).endswith("every base parameter well excited (VIF <= 10)"), excitation_summary(r)
    loose = [n for n, rsd in zip(BASE_NAMES, r.std / np.abs(r.base)) if not rsd < DEFAULT_PRECISE_RSD]
    assert loose, "the short CI run leaves some parameters imprecise"
    assert precision_summary(r).startswith(f"{len(BASE_NAMES) - len(loose)} of {len(BASE_NAMES)} base parameters "
                                           f"precise; wider than 0.2 % relative standard deviation: {', '.join(loose)} ")
    # a poorly excited record (all joints on one sine, in phase) is named by the excitation line
    tt = np.arange(20000) / RATE
    w = np.pi
    th = np.array([0.0, 0.2, 0.1]) + 0.3 * np.sin(w * tt)[:, None] * np.ones(3)
    dth = 0.3 * w * np.cos(w * tt)[:, None] * np.ones(3)
    ddth = -0.3 * w**2 * np.sin(w * tt)[:, None] * np.ones(3)
    bad = identify(tt, th, cf.inverse_dynamics(th, dth, ddth), diagnostics=False)
    assert not np.all(bad.well_excited) and "not well excited: " in excitation_summary(bad), excitation_summary(bad)


def test_urdf_from_identified_parameters(run, data, tmp_path):
    """params.toml -> `generate --params` -> a URDF whose dynamics are the identified ones (Pinocchio vs closed form)."""
    from phantom_pin.identification.files import bodies_from_params
    from phantom_pin.model import load

    r = run[4]
    params = write_params(tmp_path / "params.toml", r, source="test")
    urdf = tmp_path / "my_premium.urdf"
    mjcf = tmp_path / "my_premium.xml"
    proc = subprocess.run([sys.executable, "-m", "phantom_pin.cli", "generate", "--params", str(params),
                           "--output", str(urdf), "--mjcf", str(mjcf)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    text = urdf.read_text()
    assert "identified bodies (params.toml" in text
    bodies = bodies_from_params(load_params(params), data)
    # the one inertia solve realises the identified base combinations exactly: closed form from the free values,
    # measured 1.1e-15 relative (before its variables were normalised it stopped at a non-physical point here)
    from phantom_description.inertia import base_combinations, pi_segments

    np.testing.assert_allclose(base_combinations(pi_segments(bodies, data.lengths(), data.g)), base_combinations(r.pi),
                               rtol=1e-13, atol=0)
    model = load(urdf, limits="ignore", data=identified_data(bodies, r.pi[12:], data))
    rng = np.random.default_rng(5)
    pi_rigid = np.concatenate([r.pi[:12], np.zeros(6)])
    for _ in range(20):
        th = rng.uniform(data.theta_limits[:, 0], data.theta_limits[:, 1])
        dth, ddth = rng.normal(size=(2, 3))
        # Pinocchio on the URDF of those bodies against the closed form with the identified pi
        np.testing.assert_allclose(model.inverse_dynamics(th, dth, ddth, friction=False),
                                   cf.inverse_dynamics(th, dth, ddth, pi_rigid), rtol=1e-9, atol=1e-12)
    # friction of the identified data set is the identified one
    np.testing.assert_allclose(model.friction_model.pi, r.pi[12:], rtol=1e-12)
    # its MJCF: MuJoCo's mass matrix and gravity (projected on the three independent joints) are the
    # identified closed form's, M_q = T^-T M_theta T^-1 and g_q = T^-T N_theta
    import importlib.util

    from conftest import require

    from phantom_description.kinematics import T_THETA_TO_Q

    require(importlib.util.find_spec("mujoco") is not None, "mujoco not installed (pip install '.[sim]')")
    import mujoco
    import sim_reference as ref

    m = mujoco.MjModel.from_xml_path(str(mjcf))
    d = mujoco.MjData(m)
    adr = [m.jnt_qposadr[m.joint(n).id] for n in ref.JOINTS]
    dof = [m.jnt_dofadr[m.joint(n).id] for n in ref.JOINTS]
    Ti = np.linalg.inv(np.asarray(T_THETA_TO_Q, dtype=float))
    M = np.zeros((m.nv, m.nv))
    for th in rng.uniform(data.theta_limits[:, 0], data.theta_limits[:, 1], (10, 3)):
        d.qpos[adr], d.qvel[:] = ref.q_full(np.asarray(T_THETA_TO_Q) @ th), 0.0
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        Mq = ref.G.T @ M[np.ix_(dof, dof)] @ ref.G
        np.testing.assert_allclose(Mq, Ti.T @ cf.mass_matrix(th, r.pi) @ Ti, rtol=0, atol=1e-9 * np.abs(Mq).max())
        np.testing.assert_allclose(ref.G.T @ d.qfrc_bias[dof], Ti.T @ cf.gravity(th, r.pi), rtol=0, atol=1e-10)
    proc = subprocess.run([sys.executable, "-m", "phantom_pin.cli", "generate", "--params", str(params)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "--params needs --output" in proc.stderr
    # an estimate no physical bodies realise (S3y below m_b l3^2 at the smallest mass): exit 2, one line naming
    # the condition and "the given pi", no URDF written
    from phantom_description.inertia import MASS_MARGIN

    text = params.read_text()
    pi = r.pi.copy()
    t = base_combinations(pi)
    pi[1] += t[1] - 0.5 * MASS_MARGIN * data.lengths()["l3"] ** 2  # S3y = (pi1 + 2 pi9)/2 - (pi2 - pi3 - pi9)
    bad = tmp_path / "bad_params.toml"
    bad.write_text(text.replace(text[text.index("values = ["):].splitlines()[0],
                                f"values = [{', '.join(repr(float(v)) for v in pi)}]"))
    out = tmp_path / "bad.urdf"
    proc = subprocess.run([sys.executable, "-m", "phantom_pin.cli", "generate", "--params", str(bad), "--output",
                           str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert "the given pi is not realisable by physical bodies" in proc.stderr and "S3y" in proc.stderr, proc.stderr
    assert not out.exists()


def test_synthetic_csv_round_trip_and_command(run, data, tmp_path, capsys):
    """synthetic.write_csv writes the measurement exactly (17 digits): identify on the file gives the same
    estimate bit for bit; ``python -m phantom_pin.identification.synthetic`` writes such a file, exits 2 for bad
    input."""
    _, _, meas, _, r = run
    path = synthetic.write_csv(meas, tmp_path / "my_run.csv")
    t, th, tau = load_identification_csv(path)
    np.testing.assert_array_equal(t, meas.times)
    np.testing.assert_array_equal(th, meas.theta)
    np.testing.assert_array_equal(tau, meas.tau)
    np.testing.assert_array_equal(identify(t, th, tau, torque_delay=DELAY).base, r.base)
    short = tmp_path / "short.csv"
    assert synthetic.main([str(short), "--periods", "0.5"]) == 0
    t2, th2, _ = load_identification_csv(short)
    assert t2.size == 2001 and np.all(within_limits(th2, data.theta_limits, data.parallelogram_limits))
    assert synthetic.main([str(tmp_path / "bad.csv"), "--periods", "0"]) == 2
    assert "--periods must be in (0, 100]" in capsys.readouterr().err and not (tmp_path / "bad.csv").exists()


def test_command_line_chain_synthetic_identify_generate(run, data, tmp_path, capsys):
    """The README's chain, each command exit 0: a synthetic run's CSV -> `identify` (several records, a held-out
    one, every friction model compared, an HTML report) -> `generate --params` -> the device's URDF and MJCF. Both
    reproduce the identified rigid-body torques to 1e-9 (Pinocchio on the URDF, MuJoCo's inverse dynamics on the
    MJCF), and the friction as far as each format carries it: the MJCF the Coulomb terms as frictionloss and the
    (dissipative) viscous terms as damping, the URDF none (docs/friction.md says why)."""
    import importlib.util

    from conftest import require

    from phantom_description.kinematics import T_THETA_TO_Q
    from phantom_pin import cli
    from phantom_pin.identification import synthetic
    from phantom_pin.identification.files import load_params
    from phantom_pin.model import load

    _, _, meas, held, _ = run
    csv = synthetic.write_csv(meas, tmp_path / "run.csv")
    held_csv = synthetic.write_csv(held, tmp_path / "held.csv")
    params, urdf, mjcf, page = (tmp_path / n for n in ("params.toml", "my.urdf", "my.xml", "report.html"))
    assert cli.main(["identify", str(csv), "--out", str(params), "--torque-delay", str(DELAY), "--held-out",
                     str(held_csv), "--friction-model", "auto", "--report", str(page)]) == 0
    out = capsys.readouterr().out
    assert f"wrote {params}, {page}" in out and "<- recommended" in out and "no model mismatch found" in out
    identified = load_params(params)
    v = identified["validation"]
    assert v["comparison"]["recommended"] == "coulomb-viscous" and v["held_out_relative_rms"] < 0.02, v
    assert identified["friction"] is None and identified["identification"]["friction_model"] == "coulomb-viscous"
    html = page.read_text()
    assert html.count("<svg") == 18 and "<script" not in html and "http://" not in html.replace(
        'xmlns="http://www.w3.org/2000/svg"', "")  # self-contained: 3 figures x 3 joints x (fit, held-out)
    assert cli.main(["generate", "--params", str(params), "--output", str(urdf), "--mjcf", str(mjcf)]) == 0
    assert urdf.is_file() and mjcf.is_file()
    pi, rng = identified["pi"], np.random.default_rng(8)
    pi_rigid = np.concatenate([pi[:12], np.zeros(6)])
    states = [(rng.uniform(data.theta_limits[:, 0], data.theta_limits[:, 1]), *rng.normal(size=(2, 3)))
              for _ in range(20)]
    model = load(urdf, limits="ignore")
    np.testing.assert_allclose(model.base_parameters[:8], identified["base"][:8], rtol=1e-9)
    for th, dth, ddth in states:  # Pinocchio's rnea on the URDF against the closed form with the identified pi
        ref = cf.inverse_dynamics(th, dth, ddth, pi_rigid)
        np.testing.assert_allclose(model.inverse_dynamics(th, dth, ddth, friction=False), ref, rtol=0,
                                   atol=1e-9 * np.abs(ref).max())
    import xml.etree.ElementTree as ET

    assert ET.parse(urdf).getroot().find(".//dynamics") is None  # the URDF carries no friction
    require(importlib.util.find_spec("mujoco") is not None, "mujoco not installed (pip install '.[sim]')")
    import mujoco
    import sim_reference as sref

    m = mujoco.MjModel.from_xml_path(str(mjcf))
    d = mujoco.MjData(m)
    adr = [m.jnt_qposadr[m.joint(n).id] for n in sref.JOINTS]
    dof = [m.jnt_dofadr[m.joint(n).id] for n in sref.JOINTS]
    T = np.asarray(T_THETA_TO_Q, dtype=float)
    M = np.zeros((m.nv, m.nv))
    for th, dth, ddth in states:  # MuJoCo: M(q) qdd + bias(q, qd) on the tree, projected on the three joints
        d.qpos[adr], d.qvel[:] = sref.q_full(T @ th), 0.0
        d.qvel[dof] = sref.G @ (T @ dth)
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        tau_q = sref.G.T @ (M[np.ix_(dof, dof)] @ (sref.G @ (T @ ddth)) + d.qfrc_bias[dof])
        ref = cf.inverse_dynamics(th, dth, ddth, pi_rigid)
        np.testing.assert_allclose(T.T @ tau_q, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    # friction: Coulomb as frictionloss on theta1, theta2 and the tendon theta3; viscous as damping likewise
    tendon = m.tendon("theta3").id
    for k, (name, joint) in enumerate((("turret_joint", 0), ("shoulder_joint", 1))):
        j = m.jnt_dofadr[m.joint(name).id]
        assert m.dof_frictionloss[j] == pytest.approx(pi[12 + joint], rel=1e-12)
        assert m.dof_damping[j] == pytest.approx(pi[15 + joint], rel=1e-12)
    assert m.tendon_frictionloss[tendon] == pytest.approx(pi[14], rel=1e-12)
    assert m.tendon_damping[tendon] == pytest.approx(pi[17], rel=1e-12)
    # several records fitted together (the two halves of the run), with k-fold validation
    n = meas.times.size // 2
    halves = []
    for k, sl in enumerate((slice(0, n), slice(n, None))):
        part = synthetic.Measurement(meas.times[sl], meas.theta[sl], meas.tau[sl], meas.theta_true[sl],
                                     meas.dtheta_true[sl], meas.tau_applied[sl])
        halves.append(str(synthetic.write_csv(part, tmp_path / f"half{k}.csv")))
    two = tmp_path / "two.toml"
    assert cli.main(["identify", *halves, "--out", str(two), "--torque-delay", str(DELAY), "--folds", "3"]) == 0
    loaded = load_params(two)
    assert loaded["identification"]["records"] == 2 and loaded["validation"]["folds"] == 3
    assert np.all(np.abs(loaded["base"] - identified["base"]) < 2.0 * loaded["std"])
    capsys.readouterr()
    # --out naming the measurement itself is refused before anything is read or written
    before = csv.read_bytes()
    assert cli.main(["identify", str(csv), "--out", str(csv)]) == 2
    assert "is the measurement file" in capsys.readouterr().err and csv.read_bytes() == before
    # a report that cannot be written is found before the fit: nothing is written, not even params.toml
    fresh = tmp_path / "fresh.toml"
    assert cli.main(["identify", str(csv), "--out", str(fresh), "--report", str(tmp_path / "no" / "r.html")]) == 2
    assert "--report: folder does not exist" in capsys.readouterr().err and not fresh.exists()
    assert cli.main(["identify", str(csv), "--out", str(fresh), "--report", str(fresh)]) == 2
    assert "must be different files" in capsys.readouterr().err and not fresh.exists()

"""Identification of a device that is not eq. (11): friction models, diagnostics, validation, logs and set-ups.

The truths are synthetic devices (phantom_pin.identification.synthetic) whose plant friction is the Stribeck curve
(breakaway 1.5 x Coulomb, Stribeck velocity 0.3 rad/s, shape 2), with or without a ripple in the motor angle, or
mounted upside down with a payload. Records are short (6 s, 1.5 periods of the designed excitation) to keep CI
lean; the full contract over seeds 0-19 with the default 16 s runs is scripts/identification_monte_carlo.py's
(docs/identification.md quotes its table).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from phantom_pin import closed_form as cf
from phantom_pin.identification import (
    ModelMismatchWarning,
    Payload,
    compare_friction_models,
    design_excitation,
    identify,
    identify_records,
    prediction_error,
    synthetic,
)
from phantom_pin.identification.friction_models import DeviceFriction, extra_columns, ripple_torque, stribeck_friction

RATE = 1000.0
DELAY = 0.5 / RATE
PERIODS = 1.5  # 6 s records
CONTRACT_SEEDS = (0, 1, 2)  # CI; seeds 0-19 of the 16 s runs: scripts/identification_monte_carlo.py
STRIBECK = dict(breakaway=1.5, stribeck_velocity=0.3, stribeck_shape=2.0)


@pytest.fixture(scope="module")
def designs():
    return (design_excitation(period=4.0, harmonics=8, starts=1, seed=0),
            design_excitation(period=3.0, harmonics=6, starts=1, seed=7))


@pytest.fixture(scope="module")
def runs(designs):
    """seed -> (default device, its record, Stribeck device, its record), 6 s each."""
    out = {}
    for seed in CONTRACT_SEEDS:
        d0 = synthetic.perturbed_device(seed=seed)
        d1 = synthetic.perturbed_device(seed=seed, **STRIBECK)
        m0 = synthetic.measure(d0, designs[0].excitation, periods=PERIODS, seed=1 + 100 * seed)
        m1 = synthetic.measure(d1, designs[0].excitation, periods=PERIODS, seed=1 + 100 * seed)
        out[seed] = (d0, m0, d1, m1)
    return out


@pytest.fixture(scope="module")
def held(designs, runs):
    """Held-out runs (T = 3 s, never fitted) of the seed-0 devices: (default, Stribeck)."""
    d0, _, d1, _ = runs[0]
    return tuple(synthetic.measure(d, designs[1].excitation, periods=1, seed=5) for d in (d0, d1))


def _fit(meas, model="coulomb-viscous", **kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ModelMismatchWarning)
        r = identify(meas.times, meas.theta, meas.tau, torque_delay=DELAY, friction_model=model, **kw)
    return r, [w.message for w in caught if issubclass(w.category, ModelMismatchWarning)]


def test_friction_laws_agree_with_each_other(unlimited_model):
    """DeviceFriction without Stribeck effect and ripple is phantom_pin.friction's smooth law; the Stribeck curve has
    its limits (breakaway at rest, Coulomb far above v_s); the fit's extra columns rebuild the law exactly."""
    from phantom_pin.friction import smooth_coulomb_viscous
    from phantom_pin.simulation import simulate

    rng = np.random.default_rng(1)
    c, v = np.array([0.07, 0.025, 0.026]), np.array([0.006, 0.003, 0.0005])
    dth, th = rng.normal(size=(2, 200, 3))
    law = DeviceFriction(c, v)
    np.testing.assert_array_equal(law(th, dth), smooth_coulomb_viscous(dth, c, v, law.velocity_scale))
    s = 1.5 * c
    np.testing.assert_allclose(stribeck_friction(np.full(3, 1e-9), c, s, 0.3, 2.0, v), s + 1e-9 * v, rtol=1e-12)
    np.testing.assert_allclose(stribeck_friction(np.full(3, 30.0), c, s, 0.3, 2.0, v), c + 30 * v, rtol=1e-12)
    # the linear parameterisation of the fit: sgn C-V + (F_s - F_c) column + ripple columns
    ratio = np.array([13.3, 11.2, 11.2])
    a, b = rng.normal(size=(2, 3, 2)) * 1e-3
    vs, delta = np.array([0.3, 0.2, 0.5]), np.array([2.0, 1.0, 1.5])
    X = extra_columns("stribeck-ripple", th, dth, vs, delta, ratio, harmonics=2)
    x = np.concatenate([s - c, np.stack([a, b], axis=-1).reshape(-1)])
    rebuilt = c * np.sign(dth) + v * dth + X @ x
    np.testing.assert_allclose(rebuilt, stribeck_friction(dth, c, s, vs, delta, v) + ripple_torque(th, ratio, a, b),
                               rtol=0, atol=1e-15)
    # the plant takes a friction law of the true state: the in-model law gives the smooth friction's run
    m = unlimited_model
    law = DeviceFriction(m.friction_model.coulomb, m.friction_model.viscous)
    runs = [simulate(m, [0.0, 0.3, 0.2], [1.0, -0.5, 0.3], 0.2, 1e-3, friction=f, stops=False, motor_limit=None)
            for f in ("smooth", law)]
    np.testing.assert_allclose(runs[1].theta, runs[0].theta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(runs[1].work["friction"], runs[0].work["friction"], rtol=0, atol=1e-14)


def test_mismatch_warning_contract_on_short_records(runs):
    """ModelMismatchWarning (joint, cause): raised on a Stribeck device fitted "coulomb-viscous", not raised on the
    default synthetic run nor on the Stribeck device fitted "stribeck" (CI seeds; all 20: the Monte Carlo script)."""
    from phantom_pin.identification.diagnostics import MISMATCH_CAUSES

    for seed, (d0, m0, d1, m1) in runs.items():
        r, w = _fit(m0)
        assert not w and r.diagnostics.ok, (seed, [str(x) for x in w])
        r, w = _fit(m1)
        assert w, f"seed {seed}: no warning on a Stribeck device fitted coulomb-viscous"
        assert all(x.cause in MISMATCH_CAUSES and x.joint in ("theta1", "theta2", "theta3") for x in w)
        assert w[0].joint == "theta1" and w[0].cause == "low-speed friction", [str(x) for x in w]
        assert len(r.diagnostics.mismatches) == len(w)
        r, w = _fit(m1, "stribeck")
        assert not w, (seed, [str(x) for x in w])


def test_stribeck_fit_recovers_the_curve(runs, tmp_path):
    """On the Stribeck device: the Stribeck fit recovers the Stribeck velocity and shape within 3 of their
    standard deviations, the breakaway within 4 (it is an extrapolation to rest: no equation below min_speed enters
    the fit, and its linearised standard deviation is approximate; measured 1.1, 1.5, 3.2 on this 6 s record) and the
    base parameters within 4; the Coulomb-viscous fit of the same data is biased (what the warning is for: its
    Newey-West standard deviations widen with the structure left in the residuals, so the bias shows in the
    values more than in their z-scores)."""
    _, _, dev, meas = runs[0]
    r, _ = _fit(meas, "stribeck")
    law = dev.friction
    for name, truth, k in (("breakaway", law.breakaway, 4.0), ("stribeck_velocity", law.stribeck_velocity, 3.0),
                           ("stribeck_shape", law.stribeck_shape, 3.0)):
        est, sd = getattr(r, name), r.friction_std[name]
        assert np.all(np.abs(est - truth) < k * sd), (name, est, truth, sd)
    # joint 1 (the largest friction) is well determined: its Stribeck velocity to better than 10 %
    assert r.friction_std["stribeck_velocity"][0] < 0.1 * law.stribeck_velocity[0], r.friction_std
    assert np.all(np.abs(r.base - dev.base) < 4.0 * r.std), (r.base - dev.base) / r.std
    cv, _ = _fit(meas)
    assert abs(cv.base[11] / dev.base[11] - 1.0) > 0.2  # pi16, the viscous term of joint 1 (measured -41 %)
    # result.pi stays the 18 vector; predict adds the Stribeck excess
    assert r.pi.shape == (18,) and r.friction_model == "stribeck"
    th, dth, ddth = np.random.default_rng(2).uniform(-1, 1, (3, 50, 3))
    excess = (r.breakaway - r.coulomb) * np.sign(dth) * np.exp(-np.abs(dth / r.stribeck_velocity) ** r.stribeck_shape)
    np.testing.assert_allclose(r.predict(th, dth, ddth), cf.inverse_dynamics(th, dth, ddth, r.pi) + excess, atol=1e-15)
    # params.toml carries the named extra parameters ([friction]) exactly; the report shows them
    from phantom_pin.identification.files import load_params, write_params
    from phantom_pin.identification.report import report_html

    back = load_params(write_params(tmp_path / "p.toml", r, source="test"))
    assert back["friction"]["model"] == "stribeck"
    for name in ("breakaway", "stribeck_velocity", "stribeck_shape"):
        np.testing.assert_array_equal(back["friction"][name], getattr(r, name))
        np.testing.assert_array_equal(back["friction"][name + "_std"], r.friction_std[name])
    np.testing.assert_array_equal(back["pi"], r.pi)
    page = report_html(r, [(meas.times, meas.theta, meas.tau)])
    assert "Friction beyond eq. (11)" in page and page.count("<svg") == 9


def test_ripple_fit_and_position_warning(designs):
    """A ripple of 2 % of the continuous torque in the motor angle: the Coulomb-viscous and the Stribeck fits warn
    'position' on every joint; the Stribeck-ripple fit recovers the ripple's harmonics and is quiet."""
    dev = synthetic.perturbed_device(seed=0, ripple=0.02, **STRIBECK)
    meas = synthetic.measure(dev, designs[0].excitation, periods=PERIODS, seed=1)
    for model in ("coulomb-viscous", "stribeck"):
        _, w = _fit(meas, model)
        assert {x.joint for x in w if x.cause == "position"} == {"theta1", "theta2", "theta3"}, [str(x) for x in w]
    r, w = _fit(meas, "stribeck-ripple")
    assert not w, [str(x) for x in w]
    law = dev.friction
    H = law.ripple_cos.shape[1]
    for name in ("ripple_cos", "ripple_sin"):
        est, sd, truth = getattr(r, name), r.friction_std[name], getattr(law, name)
        assert np.all(np.abs(est[:, :H] - truth) < 4.0 * sd[:, :H] + 0.05 * np.abs(truth)), (name, est, truth)
        assert np.all(np.abs(est[:, H:]) < 4.0 * sd[:, H:])  # the harmonic the device does not have
    assert np.all(np.abs(r.base - dev.base) < 4.0 * r.std), (r.base - dev.base) / r.std


def test_diagnostics_noise_floor_and_whiteness(runs):
    """The noise floor: the residual RMS is within 20 % of it in-model, well above it with a Stribeck device fitted
    Coulomb-viscous; the filter's autocorrelation is that of filtered white noise."""
    from phantom_pin.identification import filtering
    from phantom_pin.identification.diagnostics import filter_autocorrelation

    d0, m0, d1, m1 = runs[0]
    r0, _ = _fit(m0)
    assert np.all(np.abs(r0.diagnostics.floor_ratio - 1.0) < 0.2), r0.diagnostics.summary()
    assert np.all(r0.diagnostics.correlation_ratio < 2.0)
    r1, _ = _fit(m1)
    assert r1.diagnostics.floor_ratio[0] > 1.5 and r1.diagnostics.correlation_ratio[0] > 2.0, r1.diagnostics.summary()
    # expected autocorrelation at lags of the decimation step against white noise filtered the same way
    rate, fc, step = 1000.0, 20.0, 25
    rho = filter_autocorrelation(fc, rate, step, 3)
    x = filtering.zero_phase(np.random.default_rng(0).standard_normal(400_000), fc, rate)[1000:-1000]
    emp = [np.mean(x[l * step:] * x[:x.size - l * step]) / np.mean(x * x) for l in range(4)]
    np.testing.assert_allclose(rho, emp, atol=0.01)  # 400k samples: sampling error of an autocorrelation ~ 0.005


def test_newey_west_long_run_variance():
    """newey_west of AR(1) scores s_t = a s_{t-1} + e_t estimates the long-run variance sigma^2 / (1 - a)^2 of their
    sum (within the Bartlett kernel's bias at the rule's lags, and the sampling error)."""
    from phantom_pin.identification.estimation import default_lags, newey_west

    a, n = 0.5, 200_000
    e = np.random.default_rng(3).standard_normal(n)
    s = np.empty(n)
    s[0] = e[0]
    for k in range(1, n):
        s[k] = a * s[k - 1] + e[k]
    lrv = newey_west(s[:, None], 60)[0, 0] / n
    assert lrv == pytest.approx(1.0 / (1.0 - a) ** 2, rel=0.05)  # Bartlett bias at L = 60: 2 a / ((1-a)^2 L) ~ 3 %
    assert newey_west(s[:, None], 0)[0, 0] / n == pytest.approx(1.0 / (1.0 - a**2), rel=0.02)  # lag 0: the variance
    assert default_lags(100) == 4 and default_lags(1000) == 6


def test_validation_held_out_kfold_and_comparison(runs, held):
    """Held-out errors of identify_records equal prediction_error's (an independent path); k-fold in time gives
    the same order of error; the comparison recommends Coulomb-viscous in-model and Stribeck on the Stribeck device."""
    d0, m0, d1, m1 = runs[0]
    h0, h1 = held
    r = identify(m0.times, m0.theta, m0.tau, torque_delay=DELAY, held_out=[(h0.times, h0.theta, h0.tau)], folds=3)
    e = prediction_error(r, h0.times, h0.theta, h0.tau, min_speed=r.min_speed)
    v = r.validation
    assert v["held_out"]["relative_rms"] == pytest.approx(e["relative_rms"], rel=1e-12)
    np.testing.assert_allclose(v["held_out"]["relative_rms_joint"], e["relative_rms_joint"], rtol=1e-12)
    assert v["held_out"]["relative_rms"] < 0.02 and v["kfold"]["folds"] == 3 and len(v["kfold"]["per_fold"]) == 3
    assert 0.5 < v["kfold"]["relative_rms"] / v["held_out"]["relative_rms"] < 2.0, v
    c0 = compare_friction_models([(m0.times, m0.theta, m0.tau)], held_out=[(h0.times, h0.theta, h0.tau)],
                                 torque_delay=DELAY, models=("coulomb-viscous", "stribeck"))
    assert c0.recommended == "coulomb-viscous", c0.table()
    c1 = compare_friction_models([(m1.times, m1.theta, m1.tau)], folds=3, torque_delay=DELAY,
                                 models=("coulomb-viscous", "stribeck"))
    assert c1.recommended == "stribeck" and c1.errors["coulomb-viscous"] > 2 * c1.errors["stribeck"], c1.table()
    assert c1.warnings["coulomb-viscous"] and not c1.warnings["stribeck"]


def test_several_records_fitted_together(runs):
    """identify_records on the two halves of a record (each filtered alone) agrees with the one-record fit within
    its noise, and names the record of a bad input."""
    from phantom_pin.errors import IdentificationDataError

    _, m, _, _ = runs[1]
    n = m.times.size // 2
    one, _ = _fit(m)
    halves = [(m.times[:n], m.theta[:n], m.tau[:n]), (m.times[n:], m.theta[n:], m.tau[n:])]
    with warnings.catch_warnings():
        warnings.simplefilter("error", ModelMismatchWarning)
        two = identify_records(halves, torque_delay=DELAY)
    assert two.n_records == 2
    assert np.all(np.abs(two.base - one.base) < 2.0 * two.std), (two.base - one.base) / two.std
    bad = [halves[0], (halves[1][0], halves[1][1][:, :2], halves[1][2])]
    with pytest.raises(IdentificationDataError, match="record 1: theta must have shape"):
        identify_records(bad)
    with pytest.raises(IdentificationDataError, match="list of .* triples"):
        identify_records(halves[0])


def test_logs_openhaptics_and_daq(runs, tmp_path):
    """An OpenHaptics log (HD joint angles, joint torques in mN m) and a DAQ log (counts, currents) of the same run,
    through a convention and a calibration that are not the identity, read back as the run itself."""
    from phantom_pin import cli
    from phantom_pin.device import Device, HDConvention
    from phantom_pin.errors import IdentificationDataError
    from phantom_pin.identification.files import load_params
    from phantom_pin.identification.logs import load_daq_log, load_openhaptics_log, load_record

    _, m, _, _ = runs[0]
    t, th, tau = m.times, m.theta, m.tau
    conv = HDConvention(signs=(-1, 1, -1), offsets=(0.1, -0.2, 1.3))
    j, hd = conv.joint_angles(th), conv.hd_torque(tau)
    p = tmp_path / "hd.csv"
    np.savetxt(p, np.column_stack([t, j, hd]), delimiter=",", comments="", fmt="%.17g",
               header="time,hd_joint_angle1,hd_joint_angle2,hd_joint_angle3,hd_joint_torque1,hd_joint_torque2,"
                      "hd_joint_torque3")
    (t2, th2, tau2), fmt = load_record(p, convention=conv)
    assert fmt == "openhaptics"
    np.testing.assert_allclose(th2, th, rtol=0, atol=1e-15)
    np.testing.assert_allclose(tau2, tau, rtol=1e-15, atol=1e-18)
    np.testing.assert_array_equal(load_openhaptics_log(p, conv)[1], th2)
    # the DAQ rig: counts of a calibrated device (offset, reversed encoder 1, reversed motor 3)
    dev = Device(offset=[0.05, -0.1, 0.2], encoder_direction=[-1, 1, 1], motor_direction=[1, 1, -1])
    counts = np.round(dev.encoder_direction * (th - dev.offset) / dev.quantum).astype(np.int64)
    current = dev.torque_to_current(tau)
    p = tmp_path / "daq.csv"
    np.savetxt(p, np.column_stack([t, counts, current]), delimiter=",", comments="", fmt="%.17g",
               header="time,counts1,counts2,counts3,current1,current2,current3")
    (t3, th3, tau3), fmt = load_record(p, device=dev)
    assert fmt == "daq"
    np.testing.assert_allclose(th3, dev.counts_to_theta(counts), rtol=0, atol=0)
    assert np.max(np.abs(th3 - th)) < 0.5 * dev.quantum.max() + 1e-12  # the counts of the counts: one count at most
    np.testing.assert_allclose(tau3, tau, rtol=1e-14, atol=1e-18)
    np.testing.assert_array_equal(load_daq_log(p, dev)[2], tau3)
    # the command line reads both logs with the set-up's flags, and fits what identify fits on the arrays
    direct = identify(t, th, tau, torque_delay=DELAY, diagnostics=False)
    for log, flags in ((tmp_path / "hd.csv", ["--hd-signs", "-1", "1", "-1", "--hd-offsets", "0.1", "-0.2", "1.3"]),
                       (p, ["--encoder-offset", "0.05", "-0.1", "0.2", "--encoder-direction", "-1", "1", "1",
                            "--motor-direction", "1", "1", "-1"])):
        out = tmp_path / f"{log.stem}.toml"
        assert cli.main(["identify", str(log), "--out", str(out), "--torque-delay", str(DELAY), "--folds", "0",
                         *flags]) == 0
        got = load_params(out)
        assert got["identification"]["source"].endswith("(openhaptics)" if log.stem == "hd" else "(daq)")
        # the OpenHaptics angles are theta to rounding; the DAQ's are the counts' (within half a count)
        tol = 1e-9 if log.stem == "hd" else 0.2
        assert np.all(np.abs(got["base"] - direct.base) < tol * direct.std), (got["base"] - direct.base) / direct.std
    text = p.read_text().splitlines()
    fields = text[5].split(",")
    fields[1] += ".5"  # a count that is not an integer, on file line 6
    text[5] = ",".join(fields)
    (tmp_path / "bad.csv").write_text("\n".join(text) + "\n")
    with pytest.raises(IdentificationDataError, match="line 6: counts must be integers"):
        load_record(tmp_path / "bad.csv")
    (tmp_path / "none.csv").write_text("time,a,b\n0,1,2\n")
    with pytest.raises(IdentificationDataError, match="missing column"):
        load_record(tmp_path / "none.csv")


def test_payload_torque_against_pinocchio(data, tmp_path):
    """Payload.torque (closed-form kinematics, eq. 3-5) equals Pinocchio's rnea with the payload as the URDF's
    tool_frame inertial, minus the bare arm's, upright and upside down (a world frame rotated by pi about x)."""
    from phantom_pin.model import load

    dev = synthetic.perturbed_device(seed=4)
    p = Payload(0.08, [0.01, -0.03, 0.02], np.array([[2e-5, 1e-6, 0], [1e-6, 3e-5, 2e-6], [0, 2e-6, 2.5e-5]]))
    rng = np.random.default_rng(6)
    for mounting in ("upright", "upside-down"):
        paths = []
        for k, pl in enumerate((None, p)):
            paths.append(tmp_path / f"{mounting}{k}.urdf")
            paths[-1].write_text(synthetic.plant_urdf(dev, pl, mounting))
        bare, loaded = (load(q, limits="ignore", data=dev.data).pinocchio for q in paths)
        for _ in range(10):
            th = rng.uniform(-0.6, 0.6, 3)
            dth, ddth = rng.normal(size=(2, 3))
            ref = loaded.inverse_dynamics(th, dth, ddth, False) - bare.inverse_dynamics(th, dth, ddth, False)
            got = p.torque(th, dth, ddth, mounting, dev.data.g, dev.data.lengths())
            # central differences of the Jacobians: truncation and rounding below 1e-9 of the torque
            np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
        # upside down, the bare arm's gravity is eq. (7)'s with pi11, pi12 turned
        pi = dev.pi.copy()
        pi[12:] = 0.0
        pi[10:12] *= 1.0 if mounting == "upright" else -1.0
        np.testing.assert_allclose(bare.inverse_dynamics(th, dth, ddth, False), cf.inverse_dynamics(th, dth, ddth, pi),
                                   rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="triangle inequality"):
        Payload(0.1, [0, 0, 0], np.diag([1e-5, 1e-5, 3e-5]))


def test_upside_down_with_a_payload(designs):
    """A device mounted upside down carrying a known payload: identify with both declared recovers the bare arm
    (within 4 standard deviations). The mounting only turns the gravity columns, so a fit assuming the wrong one
    gives pi11 and pi12 with the wrong sign and everything else (residuals included) the same: the residuals
    cannot tell the mounting."""
    dev = synthetic.perturbed_device(seed=3)
    pl = Payload(0.05, [0.0, -0.01, 0.0], name="force sensor")
    meas = synthetic.measure(dev, designs[0].excitation, periods=PERIODS, seed=9, mounting="upside-down", payload=pl)
    r, w = _fit(meas, mounting="upside-down", payload=pl, data=dev.data)
    assert not w and r.mounting == "upside-down" and r.payload is pl
    assert np.all(np.abs(r.base - dev.base) < 4.0 * r.std), (r.base - dev.base) / r.std
    up, _ = _fit(meas, data=dev.data)
    down, _ = _fit(meas, mounting="upside-down", data=dev.data)
    turn = np.ones(14)
    turn[6:8] = -1.0
    np.testing.assert_allclose(up.base, turn * down.base, rtol=1e-9, atol=0)
    np.testing.assert_allclose(up.residual_rms, down.residual_rms, rtol=1e-9)


def test_synthetic_command_with_a_stribeck_device(tmp_path, capsys):
    """``python -m phantom_pin.identification.synthetic FILE --breakaway 1.5 --ripple 0.01 --mounting upside-down``
    writes a run of that device; bad options exit 2 with one line."""
    from phantom_pin.identification.files import load_identification_csv

    out = tmp_path / "s.csv"
    assert synthetic.main([str(out), "--periods", "0.5", "--breakaway", "1.5", "--ripple", "0.01",
                           "--mounting", "upside-down"]) == 0
    assert "(breakaway 1.5 x Coulomb, ripple 0.01, upside down)" in capsys.readouterr().out
    assert load_identification_csv(out)[0].size == 2001
    assert synthetic.main([str(tmp_path / "bad.csv"), "--breakaway", "0.5"]) == 2
    assert "breakaway must be >= 1" in capsys.readouterr().err and not (tmp_path / "bad.csv").exists()

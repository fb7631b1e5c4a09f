"""The identification on a known truth, with every number: python scripts/identification_proof.py [--periods N].

Designs the excitation, simulates a perturbed device (phantom_pin.identification.synthetic) on the control
plant, identifies it (WLS, OLS, consistent), predicts a held-out motion, and prints the condition number, the
recovery error of every base parameter and the held-out error. Timings are ratios to the simulation's.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from phantom_pin.base_parameters import BASE_NAMES, TABLE2_BASE
from phantom_pin.identification import design_excitation, identify, prediction_error, synthetic


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--periods", type=float, default=4)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    rate, delay = 1000.0, 0.5e-3
    t0 = time.perf_counter()
    design = design_excitation(period=4.0, harmonics=8, starts=1, seed=0)
    t1 = time.perf_counter()
    device = synthetic.perturbed_device(seed=args.seed)
    meas = synthetic.measure(device, design.excitation, periods=args.periods, rate=rate, seed=1)
    held_design = design_excitation(period=3.0, harmonics=6, starts=1, seed=7)
    held = synthetic.measure(device, held_design.excitation, periods=1, rate=rate, seed=5)
    t2 = time.perf_counter()
    res = {}
    times = {}
    for method in ("wls", "ols", "consistent"):
        s = time.perf_counter()
        res[method] = identify(meas.times, meas.theta, meas.tau, method=method, torque_delay=delay)
        times[method] = time.perf_counter() - s
    sim = t2 - t1
    r = res["wls"]
    print(f"excitation: period 4 s, 8 harmonics (0.25-2 Hz); condition number {design.condition_number:.3f} "
          f"(column-scaled base regressor); max speed {design.max_speed.round(2)} rad/s, max torque "
          f"{design.max_torque.round(3)} N m (limits {design.torque_limit.round(3)})")
    print(f"data: {args.periods:g} periods = {meas.times[-1]:.1f} s at {rate:g} Hz; bandwidth {r.bandwidth:.3f} Hz, "
          f"cut-off {r.cutoff:.2f} Hz; condition number of the data {r.condition_number:.2f}; {r.n_equations} "
          f"equations, {100 * r.excluded_fraction:.0f} % dropped near zero speed; relative residual "
          f"{100 * r.relative_residual:.3f} %")
    print(f"timings (ratio to the simulation of the data, {sim:.2f} s): design {(t1 - t0) / sim:.2f}, "
          + ", ".join(f"{m} {times[m] / sim:.3f}" for m in times))
    print(f"{'name':8s} {'truth':>12s} {'Table 2':>12s} " + " ".join(f"{m + ' err %':>15s}" for m in res)
          + f" {'rsd % (wls)':>12s} {'z (wls)':>8s} {'VIF':>6s} precise")
    for k, n in enumerate(BASE_NAMES):
        errs = " ".join(f"{100 * (res[m].base[k] - device.base[k]) / abs(device.base[k]):15.4f}" for m in res)
        print(f"{n:8s} {device.base[k]:12.5e} {TABLE2_BASE[k]:12.5e} {errs} {100 * r.rsd[k]:12.4f} "
              f"{(r.base[k] - device.base[k]) / r.std[k]:8.2f} {r.vif[k]:6.2f} {'yes' if r.precise[k] else 'no'}")
    print(r.diagnostics.summary())
    truth = dataclasses.replace(r, base=device.base)
    for ms in (0.2, 0.0):
        e = prediction_error(r, held.times, held.theta, held.tau, torque_delay=delay, min_speed=ms)
        et = prediction_error(truth, held.times, held.theta, held.tau, torque_delay=delay, min_speed=ms)
        what = "outside velocity reversals (|dtheta| >= 0.2 rad/s, as the fit)" if ms else "all samples"
        print(f"held-out prediction, {what}: {100 * e['relative_rms']:.3f} % RMS (per joint "
              f"{(100 * e['relative_rms_joint']).round(3)} %); truth parameters in the same model: "
              f"{100 * et['relative_rms']:.3f} %")


if __name__ == "__main__":
    main()

"""The identification over many synthetic devices: truth x fitted friction model -> errors, sigma coverage,
held-out error, mismatch warnings, the recommended model.

    python scripts/identification_monte_carlo.py [--seeds 20] [--cache DIR] [--out results.json]

Truths (phantom_pin.identification.synthetic, each of ``--seeds`` perturbed devices, 16 s of the designed
excitation at 1 kHz, encoder counts floored, torque noise 0.5 % of the continuous torque, zero-order hold):
"in-model" (Coulomb-viscous friction, smooth), "stribeck" (breakaway 1.5 x Coulomb, Stribeck velocity 0.3 rad/s,
shape 2), "stribeck-ripple" (the same plus a ripple of 2 % of the continuous torque in the motor angle); and, with
the Coulomb-viscous fit only, "upside-down" (the in-model device hung upside down) and "payload" (a 60 g body
15 mm beside the tool axis, declared to identify). Each device also runs a held-out excitation (T = 3 s, never
fitted). Every friction model is fitted (compare_friction_models, validated on the held-out run).

Printed and written (JSON): per truth x model, the worst median |error| over the 14 base parameters, the worst
|error|, the fraction of the 14 x seeds base parameters within 2 standard deviations (Newey-West and white
residuals), the held-out torque error, the seeds with a ModelMismatchWarning (and its causes), and how often each
model was recommended. The numbers quoted in docs/identification.md come from this script.
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from pathlib import Path

import numpy as np

from phantom_pin.base_parameters import BASE_NAMES
from phantom_pin.errors import ModelMismatchWarning
from phantom_pin.identification import FRICTION_MODELS, Payload, compare_friction_models, design_excitation, synthetic

RATE, DELAY = 1000.0, 0.5e-3
TRUTHS = {
    "in-model": dict(device={}, measure={}),
    "stribeck": dict(device=dict(breakaway=1.5, stribeck_velocity=0.3), measure={}),
    "stribeck-ripple": dict(device=dict(breakaway=1.5, stribeck_velocity=0.3, ripple=0.02), measure={}),
    "upside-down": dict(device={}, measure=dict(mounting="upside-down")),
    "payload": dict(device={}, measure=dict(payload=Payload(0.06, [0.0, -0.015, 0.0], name="sensor"))),
}
#: Truths fitted with every friction model; the others with Coulomb-viscous only.
ALL_MODELS = ("in-model", "stribeck", "stribeck-ripple")


def _run(truth: str, seed: int, design, held, cache: Path | None):
    spec = TRUTHS[truth]
    device = synthetic.perturbed_device(seed=seed, **spec["device"])
    path = None if cache is None else cache / f"{truth}_{seed}.npz"
    if path is not None and path.is_file():
        z = np.load(path)
        return device, (z["t"], z["th"], z["tau"]), (z["ht"], z["hth"], z["htau"])
    m = synthetic.measure(device, design.excitation, periods=4, rate=RATE, seed=1 + 100 * seed, **spec["measure"])
    h = synthetic.measure(device, held.excitation, periods=1, rate=RATE, seed=5 + 100 * seed, **spec["measure"])
    if path is not None:
        np.savez(path, t=m.times, th=m.theta, tau=m.tau, ht=h.times, hth=h.theta, htau=h.tau)
    return device, (m.times, m.theta, m.tau), (h.times, h.theta, h.tau)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--cache", type=Path, default=None, help="folder to keep the simulated runs in (re-runs reuse them)")
    p.add_argument("--out", type=Path, default=None, help="write the results as JSON")
    p.add_argument("--truths", nargs="*", default=list(TRUTHS))
    args = p.parse_args()
    if args.cache is not None:
        args.cache.mkdir(parents=True, exist_ok=True)
    design = design_excitation(period=4.0, harmonics=8, starts=1, seed=0)
    held = design_excitation(period=3.0, harmonics=6, starts=1, seed=7)
    rows = {}
    t_sim = t_fit = 0.0
    for truth in args.truths:
        models = FRICTION_MODELS if truth in ALL_MODELS else ("coulomb-viscous",)
        per = {m: {"err": [], "z": [], "z_iid": [], "held": [], "warn": [], "causes": [], "effect": [], "stat": [],
                   "floor": [], "corr": []} for m in models}
        recommended = {m: 0 for m in models}
        payload = TRUTHS[truth]["measure"].get("payload")
        mounting = TRUTHS[truth]["measure"].get("mounting", "upright")
        for seed in range(args.seeds):
            s0 = time.perf_counter()
            device, rec, hrec = _run(truth, seed, design, held, args.cache)
            s1 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ModelMismatchWarning)
                cmp = compare_friction_models([rec], held_out=[hrec], models=models, torque_delay=DELAY,
                                              mounting=mounting, payload=payload, data=device.data)
            s2 = time.perf_counter()
            t_sim += s1 - s0
            t_fit += s2 - s1
            recommended[cmp.recommended] += 1
            for m in models:
                r = cmp.results[m]
                per[m]["err"].append((r.base - device.base) / np.abs(device.base))
                per[m]["z"].append((r.base - device.base) / r.std)
                per[m]["z_iid"].append((r.base - device.base) / r.std_iid)
                per[m]["held"].append(cmp.errors[m])
                per[m]["warn"].append(bool(cmp.warnings[m]))
                per[m]["causes"] += [c.split(": ")[1] for c in cmp.warnings[m]]
                st = r.diagnostics.structure
                # the strongest structure of any cause and joint: largest effect among tests with p < MISMATCH_P,
                # and the largest statistic per degree of freedom
                per[m]["effect"].append(max(t["effect"] for c in st for t in st[c]))
                per[m]["stat"].append(max(t["statistic"] / max(t["dof"], 1) for c in st for t in st[c]))
                per[m]["floor"].append(float(np.max(r.diagnostics.floor_ratio)))
                per[m]["corr"].append(float(np.max(r.diagnostics.correlation_ratio)))
            print(f"{truth} seed {seed}: sim {s1 - s0:.1f} s, fits {s2 - s1:.1f} s, recommended {cmp.recommended}; "
                  + "; ".join(f"{m}: max|z| {np.max(np.abs(per[m]['z'][-1])):.1f}, held {100 * cmp.errors[m]:.2f} %, "
                              f"warn {cmp.warnings[m]}" for m in models), flush=True)
        for m in models:
            err, z, zi = (np.array(per[m][k]) for k in ("err", "z", "z_iid"))
            causes = sorted(set(per[m]["causes"]))
            rows[(truth, m)] = {
                "worst_median_abs_error_pct": float(100 * np.max(np.median(np.abs(err), axis=0))),
                "worst_median_parameter": BASE_NAMES[int(np.argmax(np.median(np.abs(err), axis=0)))],
                "max_abs_error_pct": float(100 * np.max(np.abs(err))),
                "median_abs_error_pct": (100 * np.median(np.abs(err), axis=0)).round(3).tolist(),
                "coverage_2sigma": float(np.mean(np.abs(z) <= 2.0)),
                "coverage_2sigma_iid": float(np.mean(np.abs(zi) <= 2.0)),
                "coverage_2sigma_per_parameter": np.mean(np.abs(z) <= 2.0, axis=0).round(3).tolist(),
                "held_out_error_pct_mean": float(100 * np.mean(per[m]["held"])),
                "held_out_error_pct_max": float(100 * np.max(per[m]["held"])),
                "seeds_warned": int(np.sum(per[m]["warn"])),
                "seeds": args.seeds,
                "causes": causes,
                "recommended": recommended[m],
                "largest_structure_effect_pct": float(100 * np.max(per[m]["effect"])),
                "smallest_largest_structure_effect_pct": float(100 * np.min(per[m]["effect"])),
                "largest_statistic_per_dof": float(np.max(per[m]["stat"])),
                "smallest_largest_statistic_per_dof": float(np.min(per[m]["stat"])),
                "floor_ratio_max": float(np.max(per[m]["floor"])),
                "correlation_ratio_max": float(np.max(per[m]["corr"])),
            }
    print(f"\nsimulations {t_sim:.0f} s, fits and validation {t_fit:.0f} s "
          f"(OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')})\n")
    print("| truth | fitted | worst median error % (parameter) | max error % | within 2 sigma (Newey-West / white) "
          "| held-out error % (mean, max) | seeds warned | causes | recommended |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (truth, m), v in rows.items():
        print(f"| {truth} | {m} | {v['worst_median_abs_error_pct']:.2f} ({v['worst_median_parameter']}) | "
              f"{v['max_abs_error_pct']:.1f} | {100 * v['coverage_2sigma']:.1f} % / {100 * v['coverage_2sigma_iid']:.1f} % | "
              f"{v['held_out_error_pct_mean']:.2f}, {v['held_out_error_pct_max']:.2f} | {v['seeds_warned']} of "
              f"{v['seeds']} | {', '.join(v['causes']) or '-'} | {v['recommended']} of {v['seeds']} |")
    print("\nstrongest structure per run (largest effect of any test, % of the residual RMS; largest Wald statistic "
          "per degree of freedom): the range over the seeds; largest floor and correlation ratios")
    print("| truth | fitted | effect % (min, max) | statistic / dof (min, max) | floor ratio max | correlation ratio max |")
    print("|---|---|---|---|---|---|")
    for (truth, m), v in rows.items():
        print(f"| {truth} | {m} | {v['smallest_largest_structure_effect_pct']:.1f}, {v['largest_structure_effect_pct']:.1f} "
              f"| {v['smallest_largest_statistic_per_dof']:.1f}, {v['largest_statistic_per_dof']:.1f} | "
              f"{v['floor_ratio_max']:.2f} | {v['correlation_ratio_max']:.2f} |")
    if ("in-model", "coulomb-viscous") in rows:
        v = rows[("in-model", "coulomb-viscous")]
        print("\nin-model, coulomb-viscous, per base parameter: median |error| %, within 2 sigma")
        print("| " + " | ".join(BASE_NAMES) + " |")
        print("|" + "---|" * len(BASE_NAMES))
        print("| " + " | ".join(f"{e:.2f}" for e in v["median_abs_error_pct"]) + " |")
        print("| " + " | ".join(f"{100 * c:.0f} %" for c in v["coverage_2sigma_per_parameter"]) + " |")
    if args.out is not None:
        args.out.write_text(json.dumps({f"{t} | {m}": v for (t, m), v in rows.items()}, indent=1), encoding="utf-8")


if __name__ == "__main__":
    main()

"""Per-call times of phantom_pin's model, checked vs unchecked (model.fast), against raw pin.rnea.

Run: python scripts/bench_model.py [--n 20000]. Prints microseconds per call (best of 5 repeats) and the
ratio to raw ``pin.rnea`` on the mimic model in the same process. Informational only: no test asserts times.
"""

from __future__ import annotations

import argparse
import timeit

import numpy as np
import pinocchio as pin

from phantom_pin.model import load


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000, help="calls per repeat")
    args = ap.parse_args()
    model = load()
    f = model.fast
    th, dth, ddth = np.array([0.1, 0.2, 0.15]), np.array([0.5, -1.0, 2.0]), np.array([3.0, -2.0, 1.0])
    tau = f.inverse_dynamics(th, dth, ddth)
    m, d, q, v, a = model.pin_model, model.pin_data, f.to_q(th), f.to_q(dth), f.to_q(ddth)
    cases = {
        "raw pin.rnea (q coordinates)": lambda: pin.rnea(m, d, q, v, a),
        "raw pin.crba (q coordinates)": lambda: pin.crba(m, d, q),
        "inverse_dynamics  checked": lambda: model.inverse_dynamics(th, dth, ddth),
        "inverse_dynamics  fast": lambda: f.inverse_dynamics(th, dth, ddth, True),
        "inverse_dynamics  fast, no friction": lambda: f.inverse_dynamics(th, dth, ddth, False),
        "mass_matrix       checked": lambda: model.mass_matrix(th),
        "mass_matrix       fast": lambda: f.mass_matrix(th),
        "forward_dynamics  checked": lambda: model.forward_dynamics(th, dth, tau),
        "forward_dynamics  fast": lambda: f.forward_dynamics(th, dth, tau, True),
        "coriolis_matrix   fast": lambda: f.coriolis_matrix(th, dth),
        "gravity           fast": lambda: f.gravity(th),
        "jacobian spatial  fast": lambda: f.jacobian(th, "spatial"),
    }
    times = {k: min(timeit.repeat(fn, number=args.n, repeat=5)) / args.n * 1e6 for k, fn in cases.items()}
    base = times["raw pin.rnea (q coordinates)"]
    N = 10_000
    rng = np.random.default_rng(0)
    TH = np.tile(th, (N, 1)) + rng.uniform(-0.05, 0.05, (N, 3))
    DT, DD = rng.normal(size=(N, 3)), rng.normal(size=(N, 3))
    t_batch = min(timeit.repeat(lambda: model.inverse_dynamics_batch(TH, DT, DD), number=3, repeat=3)) / 3 / N * 1e6
    times["inverse_dynamics_batch (per state, N=10k, 1 thread)"] = t_batch
    print(f"pin {pin.__version__}, {args.n} calls x 5 repeats (best), microseconds per call")
    for k, t in times.items():
        print(f"  {k:<52s} {t:7.2f} us   {t / base:5.2f} x raw rnea")


if __name__ == "__main__":
    main()

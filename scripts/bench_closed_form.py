"""Time one million states of phantom_pin.closed_form.inverse_dynamics and .regressor.

Prints wall times (best of a few runs) and their ratio to a numpy baseline of comparable size run in the
same process: a plain (1e6, 3, 18) @ (18,) matrix-vector product, i.e. tau = Y pi with Y already formed.
Usage: python scripts/bench_closed_form.py [n_states]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from phantom_pin import closed_form as cf


def best_of(f, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(n: int = 1_000_000) -> None:
    rng = np.random.default_rng(0)
    th, dq, ddq = rng.uniform(-1.0, 1.0, (3, n, 3))
    Y = rng.normal(size=(n, 3, 18))
    pi = np.array(cf.PI)
    t_base = best_of(lambda: Y @ pi)
    t_id = best_of(lambda: cf.inverse_dynamics(th, dq, ddq))
    t_reg = best_of(lambda: cf.regressor(th, dq, ddq))
    print(f"states: {n}")
    print(f"numpy baseline (n,3,18) @ (18,): {t_base * 1e3:8.1f} ms")
    print(f"inverse_dynamics:                {t_id * 1e3:8.1f} ms  ({t_id / t_base:5.1f} x baseline)")
    print(f"regressor (n,3,18):              {t_reg * 1e3:8.1f} ms  ({t_reg / t_base:5.1f} x baseline)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000)

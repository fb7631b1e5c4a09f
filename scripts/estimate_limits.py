"""Reproduce the estimate of the turret and shoulder ranges in the data file (docs/limits.md).

A 5-degree grid search over symmetric theta1 ranges and [theta2], [theta3] ranges, with the parallelogram
limit applied, for the ranges whose reachable tool-point workspace has the vendor's extents
(381 x 267 x 191 mm). Prints the best fits (max extent error in mm) and where the data file's choice ranks.
Runs in about a minute.  Usage: python scripts/estimate_limits.py
"""

from __future__ import annotations

import itertools

import numpy as np

from phantom_description.device_data import load_device_data
from phantom_description.workspace import workspace_extents


def main() -> None:
    data = load_device_data()
    L, par, target = data.lengths(), data.parallelogram_limits, data.vendor_workspace * 1e3
    fits = []
    for t1m, a, b, c, e in itertools.product(range(20, 61, 5), range(-30, 21, 5), range(-20, 71, 5),
                                             range(-30, 31, 5), range(-20, 91, 5)):
        if b < a + 10 or e < c + 10:
            continue
        lim = np.radians([[-t1m, t1m], [a, b], [c, e]])
        try:
            ext = workspace_extents(lim, par, L["l1"], L["l2"], n=13) * 1e3
        except ValueError:
            continue
        err = np.abs(ext - target).max()
        if err < 8:
            fits.append((err, t1m, a, b, c, e, ext))
    fits.sort(key=lambda f: f[0])
    print("max err [mm]  theta1 +-  theta2 range  theta3 range  extents [mm]  zero inside")
    for err, t1m, a, b, c, e, ext in fits[:20]:
        inside = a < 0 < b and c < 0 < e
        print(f"{err:8.1f}      {t1m:3d}       [{a:4d}, {b:3d}]   [{c:4d}, {e:3d}]   {np.round(ext).astype(int)}  {inside}")
    chosen = np.degrees(data.theta_limits)
    ext = workspace_extents(data.theta_limits, par, L["l1"], L["l2"]) * 1e3
    print(f"data file: theta limits {chosen.round(1).tolist()} deg -> extents {ext.round(1)} mm "
          f"(vendor {target} mm)")


if __name__ == "__main__":
    main()

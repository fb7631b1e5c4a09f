#!/usr/bin/env python
"""Regenerate docs/screenshot.png: the arm's static meshcat page at a pose, rendered in headless Chromium.

    python scripts/make_screenshot.py [--theta T1 T2 T3] [--out docs/screenshot.png]

Rerunnable; needs Chromium (chromium or chromium-browser on PATH). The page is written to a temporary
directory and removed afterwards.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the Chromium helper shared with tests/test_browser.py
sys.path.insert(0, str(ROOT))

import browser  # noqa: E402

from phantom_pin.viz import export_pose_html  # noqa: E402

DEFAULT_THETA = (0.35, 0.3, 0.15)  # rad: turret, shoulder, forearm (absolute); inside the joint limits


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--theta", type=float, nargs=3, default=DEFAULT_THETA, metavar=("T1", "T2", "T3"))
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "screenshot.png")
    ap.add_argument("--size", type=int, nargs=2, default=(1024, 768), metavar=("W", "H"))
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        page = export_pose_html(args.theta, Path(tmp) / "pose.html")
        png = browser.screenshot(page, Path(tmp) / "shot.png", virtual_time_ms=2000, size=tuple(args.size))
        args.out.write_bytes(png.read_bytes())
    print(f"wrote {args.out} (theta = {list(args.theta)} rad)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

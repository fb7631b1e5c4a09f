"""The arm's self-contained pages in the site (``pages/``), written by the package itself when the site is built.

- ``pages/arm.html``: the arm at the README picture's pose (``phantom-description show --theta ...``);
- ``pages/workspace.html``: the 10 s workspace sweep, looping (``show --trajectory workspace``);
- ``pages/teleoperation.html``: the default 6 s teleoperation run, master and slave (``teleop --html``);
- a picture of each, rendered in headless Chromium (tests/browser.py, as scripts/make_screenshot.py renders the
  README's: the docs build needs Chromium), and the pictures the gallery shows of the studies (the force
  capability map, the Z-width, the thermal force), copied from the repository.

Every page is the one the command writes (byte for byte the same function); the gallery (docs/gallery.md) links
them. A failure fails the build.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

#: Pictures of the repository copied next to the pages (the gallery shows them in raw HTML, which Sphinx does not
#: collect).
PICTURES = ("docs/force_capability.png", "docs/zwidth.png", "docs/thermal_force.png")
#: The pages, and how long (virtual time [ms]) Chromium plays each before its picture.
PAGES = {"arm": 2000, "workspace": 4000, "teleoperation": 6000}


def write_pages(app):
    if app.builder.format != "html":
        return
    import importlib.util

    root = Path(app.confdir).parent
    out = Path(app.outdir) / "pages"
    out.mkdir(parents=True, exist_ok=True)
    spec = importlib.util.spec_from_file_location("make_screenshot", root / "scripts" / "make_screenshot.py")
    theta = None
    for line in spec.loader.get_source("make_screenshot").splitlines():
        if line.startswith("DEFAULT_THETA = "):
            theta = [float(x) for x in line.split("(")[1].split(")")[0].split(",")]
    from phantom_pin.teleoperation import run_teleoperation
    from phantom_pin.teleoperation.page import export_teleop_html
    from phantom_pin.viz import export_pose_html, export_trajectory_html
    from phantom_pin.viz.trajectory import workspace_sweep

    export_pose_html(theta, out / "arm.html")
    export_trajectory_html(*workspace_sweep(), out / "workspace.html")
    export_teleop_html(run_teleoperation("panda", duration=6.0), out / "teleoperation.html")
    for picture in PICTURES:
        shutil.copy2(root / picture, out / Path(picture).name)
    sys.path.insert(0, str(root / "tests"))
    import browser  # the Chromium helper of the tests and scripts/make_screenshot.py

    if browser.find_chromium() is None:
        raise RuntimeError("the docs build renders the gallery's pictures in headless Chromium: install it "
                           "(Debian: apt-get install chromium)")
    for name, virtual_ms in PAGES.items():
        browser.screenshot(out / f"{name}.html", out / f"{name}.png", virtual_time_ms=virtual_ms, size=(800, 600),
                           timeout=120)


def setup(app):
    app.connect("builder-inited", write_pages)
    return {"parallel_read_safe": True, "parallel_write_safe": True}

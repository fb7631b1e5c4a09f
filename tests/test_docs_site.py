"""The documentation site (`bash run.sh docs` builds it into site/; CI builds it before the tests): every page opens in
headless Chromium with no console error and no network request, the gallery's pictures and an embedded meshcat page
show the arm, and every public name of both packages has an API entry. Locally the tests skip when site/ is not
built; under CI they fail."""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np
import pytest
from conftest import require, require_chromium

ROOT = Path(__file__).resolve().parents[1]
SITE = ROOT / "site"

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def site() -> Path:
    require((SITE / "README.html").is_file(), "the documentation site (bash run.sh docs builds it into site/)")
    return SITE


@pytest.fixture(scope="module")
def chromium(site):
    import importlib.util

    require_chromium()
    require(importlib.util.find_spec("websocket") is not None, "websocket-client (the test extra) for the site tests")
    from cdp import Chromium

    with Chromium() as c:
        yield c


def _pages(site: Path) -> list[Path]:
    return sorted(p for p in site.rglob("*.html") if not p.is_relative_to(site / "pages")
                  and not p.is_relative_to(site / "_static"))


def test_every_page_renders_without_console_errors_or_network(site, chromium):
    """Every page of the site (documents, notebooks, the API reference, search, the index), as a reader opens it
    from disk: no console error or uncaught exception, no request beyond the site's own files, no broken image."""
    pages = _pages(site)
    assert len(pages) > 40, len(pages)
    bad = []
    for page in pages:
        r = chromium.open(page.as_uri(), settle=0.2)
        if r.errors or r.remote or r.broken_images:
            bad.append(f"{page.relative_to(site)}: errors {r.errors[:3]} remote {r.remote[:3]} images "
                       f"{r.broken_images[:3]}")
    assert not bad, "\n".join(bad)


def test_the_arms_pages_render_without_errors_or_network(site, chromium):
    for name in ("arm", "workspace", "teleoperation"):
        r = chromium.open((site / "pages" / f"{name}.html").as_uri(), settle=2.0)
        assert not r.errors and not r.remote, (name, r.errors, r.remote)


def _arm_pixels(png: Path) -> tuple[float, int]:
    """(fraction of pixels that differ from the most common colour, number of distinct colours) of a picture."""
    import browser

    img = browser.load_png(png)[..., :3].reshape(-1, 3)
    colours, counts = np.unique(img, axis=0, return_counts=True)
    return 1.0 - counts.max() / img.shape[0], len(colours)


def test_gallery_pictures_show_the_arm(site, chromium, tmp_path):
    """The gallery's pictures load and are pictures (not blank); the arm's, rendered by the build from the arm's own
    page, holds the description's colours over a good part of it."""
    r = chromium.open((site / "docs" / "gallery.html").as_uri(), settle=1.0)
    assert not r.errors and not r.remote and not r.broken_images, r
    n = chromium.evaluate("document.querySelectorAll('.nbgallery-card img').length")
    assert n >= 12, n  # 3 pages, 3 studies, the notebooks
    for name in ("arm", "workspace", "teleoperation"):
        covered, colours = _arm_pixels(site / "pages" / f"{name}.png")
        assert covered > 0.05 and colours > 50, (name, covered, colours)


def test_an_embedded_meshcat_page_shows_the_arm(site, chromium, tmp_path):
    """Notebook 03's inline viewer (meshcat's srcdoc iframe) draws the arm inside the site's page."""
    r = chromium.open((site / "notebooks" / "03_visualisation.html").as_uri(), settle=4.0)
    assert not r.errors and not r.remote, r
    box = chromium.evaluate("(() => { const f = document.querySelector('iframe'); f.scrollIntoView(); "
                            "const b = f.getBoundingClientRect(); return {x: b.x, y: b.y, width: b.width, "
                            "height: b.height}; })()")
    chromium.pump(2.0)
    assert box["width"] > 200 and box["height"] > 200, box
    shot = chromium.screenshot(tmp_path / "viewer.png", clip=box)
    covered, colours = _arm_pixels(shot)
    assert covered > 0.03 and colours > 50, (covered, colours)


def _inventory(site: Path) -> set[str]:
    """The object names of the site's Sphinx inventory (objects.inv)."""
    data = (site / "objects.inv").read_bytes()
    head = b"".join(data.split(b"\n", 4)[:4])
    assert head.startswith(b"# Sphinx inventory version 2"), head[:40]
    body = zlib.decompress(data.split(b"\n", 4)[4]).decode("utf-8")
    return {line.split(" ", 1)[0] for line in body.splitlines() if line.startswith(("phantom_pin", "phantom_desc"))}


def _defined_in(package, name: str) -> str:
    """The module that defines ``package.name``: where a function or class says it was defined, else the module the
    package's face serves it from, else the submodule whose __all__ lists it (data such as PACKAGE_PATH)."""
    import importlib
    import sys

    obj = getattr(package, name)
    module = getattr(obj, "__module__", None)
    if isinstance(module, str) and module.startswith(package.__name__) and callable(obj):
        return module
    lazy = getattr(package, "_LAZY", {})
    if name in lazy:
        return importlib.util.resolve_name(lazy[name], package.__name__)
    for mod_name, mod in sorted(sys.modules.items()):
        if mod_name.startswith(package.__name__ + ".") and name in getattr(mod, "__all__", ()):
            return mod_name
    raise AssertionError(f"no module of {package.__name__} defines {name}")


def test_every_public_name_has_an_api_entry(site):
    """Every name of phantom_pin.__all__ and phantom_description.__all__ is an entry of the site's API reference,
    under the module that defines it (the inventory Sphinx writes, objects.inv)."""
    import importlib.util  # noqa: F401 - _defined_in's resolve_name

    import phantom_description
    import phantom_pin

    names = _inventory(site)
    missing = []
    for package in (phantom_pin, phantom_description):
        for name in package.__all__:
            if name.startswith("__"):
                continue
            where = _defined_in(package, name)
            if f"{where}.{name}" not in names:
                missing.append(f"{package.__name__}.{name} (as {where}.{name})")
    assert len(names) > 500 and not missing, missing


def test_notebook_tables_render_as_tables(site):
    """The notebooks print their tables as Markdown (IPython.display.Markdown): on the site each is an HTML table,
    not a paragraph of pipes (myst-nb renders such outputs as CommonMark, without tables, unless told MyST)."""
    import re

    for name in ("01_kinematics", "02_dynamics", "05_control", "05b_device"):
        html = (site / "notebooks" / f"{name}.html").read_text(encoding="utf-8")
        assert "<table" in html, name
        paragraphs = re.findall(r"<p>(.*?)</p>", html, flags=re.S)
        # a table's delimiter row (|---|, which the typographer turns into an em dash) inside a paragraph
        pipes = [p[:80] for p in paragraphs if re.search(r"\|\s*(?:-{3}|\u2014|\u2013)", p)]
        assert not pipes, (name, pipes)

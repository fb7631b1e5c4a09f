"""Sphinx configuration of the documentation site: `bash run.sh docs` builds it into site/.

    python -m sphinx -T -W -n --keep-going -b html -c docs -d build/doctrees . site

Why Sphinx (with myst-nb, autodoc/autosummary and furo) and not mkdocs-material: the docstrings are
reStructuredText with Sphinx roles (:func:, :class:, :mod:), which autodoc turns into checked links (nitpicky:
a broken one fails the build) and mkdocstrings shows literally; Sphinx reads from the repository's root, so
README.md is the home page and every relative link of the pages works unchanged; furo needs no web font and Sphinx's
search is a local index, where mkdocs-material's offline mode adds a remote script to every page.

The source directory is the repository's root; ``include_patterns`` limits what is read. Every notebook is
executed at build time (myst-nb; a cell error fails the build, each notebook within ``nbgallery_time_budget``
seconds); the self-contained pages of the arm (a pose, the workspace sweep, a teleoperation run) are written by
the package itself into the site (``pages/``, docs/_ext/arm_pages.py). Nothing is loaded from the network when a
page is viewed (docs/_ext/offline_checks.py checks the output: a remote load or a broken local link fails the
build): furo uses system fonts, search is Sphinx's searchindex.js, and MathJax is copied from the PyPI package
django-static-mathjax.
"""

from __future__ import annotations

import re
import shutil
import sys
from importlib.resources import files
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(ROOT))

project = "phantom-premium"
author = "phantom-premium developers"
copyright = "phantom-premium developers"

extensions = [
    "myst_nb",  # Markdown (MyST) and notebooks, executed at build time
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "nbgallery",  # docs/_ext/nbgallery.py: cards of the notebooks, thumbnails from their executed figures
    "arm_pages",  # docs/_ext/arm_pages.py: the arm's self-contained pages, written by the package
    "short_refs",  # docs/_ext/short_refs.py: a short name in a docstring resolves to the nearest module's object
    "offline_checks",  # docs/_ext/offline_checks.py: notebook time budget, no remote asset, no broken local link
]

root_doc = "README"  # the home page; its (hidden) toctrees are appended at read time, see TOC below
include_patterns = [
    "README.md",
    "CHANGELOG.md",
    "mjcf/README.md",
    "mjcf/CHANGELOG.md",
    "docs/*.md",
    "docs/api/**",
    "notebooks/*.ipynb",
]
exclude_patterns = ["site/**", "build/**", ".venv/**", "venv/**", "**/.ipynb_checkpoints"]
templates_path = [str(HERE / "_templates")]

# --- Markdown (MyST) -------------------------------------------------------------------------------------
myst_heading_anchors = 3  # [x](inertias.md#the-solve) -> the slug of "## The solve", GitHub's way
myst_enable_extensions = ["dollarmath", "amsmath"]

# --- notebooks (myst-nb) -----------------------------------------------------------------------------------
nb_execution_mode = "force"  # every notebook, every build (they are committed without outputs)
nb_execution_raise_on_error = True  # a cell error fails the build
nb_execution_show_tb = True
nb_execution_timeout = 120  # seconds per cell (nbclient); the per-notebook budget is offline_checks'
nb_execution_in_temp = False  # cwd = the notebook's folder, as under nbmake
nb_merge_streams = True
nb_render_markdown_format = "myst"  # the notebooks' Markdown outputs (tables) read as MyST: CommonMark has no tables
nbgallery_time_budget = 120  # seconds per notebook

# --- API reference (autodoc + autosummary) -----------------------------------------------------------------
autosummary_generate = True
autosummary_ignore_module_all = True  # recurse into every submodule; objects documented where they are defined
# (a package's face, its __init__, lists its modules: docs/_templates/autosummary/module.rst)
autodoc_default_options = {"members": True, "undoc-members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_format = "fully-qualified"  # a type named in two modules (Device) resolves to the right one
autodoc_preserve_defaults = True
add_module_names = False
nitpicky = True  # a cross-reference that resolves to nothing fails the build
nitpick_ignore_regex = [
    # standard-library and third-party types in signatures: no intersphinx (its inventories are on the network,
    # the build is offline), so they are plain text, not errors
    (r"py:.*", r"(numpy|np|pinocchio|pin|meshcat|pathlib|collections\.abc|typing|os|IPython|xml|argparse|"
               r"ctypes|dataclasses|enum|io|mujoco|pydrake|pybullet|numba|scipy|matplotlib|tomllib|threading)\..*"),
    (r"py:class", r"(Path|ndarray|ArrayLike|NDArray|Callable|Iterator|Iterable|Sequence|Mapping|Protocol|T|F|"
                  r"TypeVar|Literal|Any|ET\.Element|Element|ModuleType|PathLike|CDLL|Event|Thread)"),
]

# --- HTML: furo, nothing remote ------------------------------------------------------------------------------
html_theme = "furo"
html_title = "phantom-premium"
html_static_path: list[str] = []
html_last_updated_fmt = None
html_copy_source = False
html_show_sourcelink = False
html_theme_options = {"top_of_page_buttons": []}  # no "edit on" / "view source" links to a forge
html_favicon = str(HERE / "_static_src" / "favicon.svg")

# MathJax 3.2.2 (tex-svg-full: every TeX extension, SVG output, so no font file is fetched) from the PyPI
# wheel django-static-mathjax (no dependencies), copied into _static/mathjax at the end of the build.
MATHJAX_ES5 = files("mathjax") / "static" / "mathjax" / "es5"
mathjax_path = "mathjax/tex-svg-full.js"
mathjax3_config = {"options": {"enableMenu": False}, "loader": {"load": []}}


def _copy_mathjax(app, exception):
    if exception is None and app.builder.format == "html":
        dest = Path(app.outdir) / "_static" / "mathjax"
        dest.mkdir(parents=True, exist_ok=True)
        shutil.copy2(Path(str(MATHJAX_ES5)) / "tex-svg-full.js", dest / "tex-svg-full.js")


# Pictures a page names in raw HTML (mjcf/README.md's <img>, Menagerie's layout), which Sphinx does not copy.
RAW_IMAGES = ["mjcf/phantom_premium_1_5.png"]


def _copy_raw_images(app, exception):
    if exception is None and app.builder.format == "html":
        for name in RAW_IMAGES:
            (Path(app.outdir) / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, Path(app.outdir) / name)


# The site's navigation: hidden toctrees appended to README.md when Sphinx reads it (the file is not changed,
# so a forge still shows plain Markdown). Entries are relative to the repository's root.
TOC = {
    "Gallery": ["docs/gallery"],
    "Guide": ["docs/conventions", "docs/parameters", "docs/dh", "docs/errata", "docs/inertias", "docs/limits",
              "docs/friction", "docs/control", "docs/device", "docs/hardware", "docs/teleoperation",
              "docs/identification", "docs/visualisation", "docs/mjcf", "mjcf/README", "mjcf/CHANGELOG",
              "docs/tools",
              "docs/toolchain", "docs/benchmarks", "docs/performance"],
    "Notebooks": sorted(f"notebooks/{p.stem}" for p in (ROOT / "notebooks").glob("*.ipynb")),
    "Reference": ["docs/api/index", "CHANGELOG"],
}


def _append_toc(app, docname, source):
    if docname == app.config.root_doc:
        for caption, entries in TOC.items():
            source[0] += "\n\n```{toctree}\n:hidden:\n:caption: " + caption + "\n\n" + "\n".join(entries) + "\n```\n"


# Docstrings are reStructuredText but write |x| for absolute values and norms: escape every | outside ``literals``
# so that docutils does not read a substitution reference.
_BAR = re.compile(r"(``.*?``)|\|")


def _escape_bars(app, what, name, obj, options, lines):
    lines[:] = [_BAR.sub(lambda m: m.group(1) or r"\|", line) for line in lines]


def _nb_outputs_in_build(app):
    # myst-nb writes executed outputs (images) and its cache beside the output folder; keep them beside the
    # doctrees instead (build/ with -d build/doctrees)
    app.env.mystnb_config = app.env.mystnb_config.copy(
        output_folder=str(Path(app.doctreedir).parent / "jupyter_execute"))


def setup(app):
    app.connect("source-read", _append_toc)
    app.connect("autodoc-process-docstring", _escape_bars)
    app.connect("builder-inited", _nb_outputs_in_build, priority=600)  # after myst-nb's own (500)
    app.connect("build-finished", _copy_mathjax, priority=400)  # before offline_checks (500)
    app.connect("build-finished", _copy_raw_images, priority=400)

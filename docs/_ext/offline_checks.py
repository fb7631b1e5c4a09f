"""Build-time checks of the documentation site; each failure is a Sphinx warning (fatal under ``-W``).

- every executed notebook ran within ``nbgallery_time_budget`` seconds (myst-nb records the runtime);
- nothing in the output would be fetched from the network when a page is viewed: no ``<script src>``,
  ``<link href>``, ``<img src>``, ``<iframe src>``, CSS ``url()`` / ``@import`` or JS ``import``/``fetch`` of an
  ``http(s)://`` or protocol-relative URL, in any .html/.css/.js of the output, iframe ``srcdoc`` pages included.
  Plain links (``<a href>``) and XML namespace names are not loads and are allowed;
- every local link and source of the output (``href``, ``src`` that are neither remote, nor ``data:``, ``mailto:``,
  ``javascript:`` nor a fragment) names a file of the output: a page's raw HTML (the gallery's cards) is not
  checked by Sphinx itself.
"""

from __future__ import annotations

import html
import re
from pathlib import Path

from sphinx.util import logging

logger = logging.getLogger(__name__)

REMOTE = r"(?:https?:)?//[^\s\"'<>)]+"
LOADS = [
    re.compile(r"<(?:script|img|iframe|source|audio|video|embed)\b[^>]*?\bsrc\s*=\s*[\"']?(" + REMOTE + ")", re.I),
    re.compile(r"<link\b[^>]*?\bhref\s*=\s*[\"']?(" + REMOTE + ")", re.I),
    re.compile(r"@import\s+(?:url\()?\s*[\"']?(" + REMOTE + ")", re.I),
    re.compile(r"url\(\s*[\"']?(" + REMOTE + ")", re.I),
    re.compile(r"\b(?:importScripts|fetch|import)\s*\(\s*[\"'](" + REMOTE + ")", re.I),
]


def remote_loads(text: str):
    """(url, pattern index) of every network load in ``text`` (HTML, CSS or JS; srcdoc unescaped)."""
    found = []
    for chunk in (text, html.unescape(text)):
        for k, pattern in enumerate(LOADS):
            found += [(m.group(1), k) for m in pattern.finditer(chunk)]
    return sorted(set(found))


LOCAL = re.compile(r"""<(?:a|link|script|img|iframe|source)\b[^>]*?\b(?:href|src)\s*=\s*["']([^"'#][^"']*)["']""",
                   re.I)


def broken_local_links(out: Path, page: Path, text: str) -> list[str]:
    """The local targets of ``page`` (in the site ``out``) that name no file."""
    bad = []
    for target in LOCAL.findall(text):
        if re.match(r"[a-z][a-z0-9+.-]*:", target, re.I) or target.startswith("//"):
            continue  # remote, data:, mailto:, javascript:
        path = target.split("#", 1)[0].split("?", 1)[0]
        if not path:
            continue
        dest = (page.parent / path).resolve()
        if not dest.exists():
            bad.append(target)
    return bad


def check_output(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    out = Path(app.outdir)
    for path in sorted(out.rglob("*")):
        if path.suffix not in (".html", ".css", ".js") or not path.is_file():
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        for url, _ in remote_loads(text):
            logger.warning("%s loads a remote resource: %s", path.relative_to(out), url, type="offline")
        if path.suffix == ".html" and not path.is_relative_to(out / "pages"):  # the arm's pages hold data: URLs only
            for target in broken_local_links(out, path, text):
                logger.warning("%s links a file the site does not have: %s", path.relative_to(out), target,
                               type="offline")


def check_runtimes(app, env):
    from myst_nb.sphinx_ import NbMetadataCollector

    budget = app.config.nbgallery_time_budget
    for docname in sorted(env.all_docs):
        data = NbMetadataCollector.get_exec_data(env, docname)
        if not data:
            continue
        runtime = data.get("runtime") or 0.0
        logger.info("notebook %s executed in %.1f s (%s)", docname, runtime, data.get("method"))
        if runtime > budget:
            logger.warning("notebook %s took %.0f s > %d s", docname, runtime, budget, type="nbtime")


def setup(app):
    app.add_config_value("nbgallery_time_budget", 120, "env")
    app.connect("env-check-consistency", check_runtimes)
    app.connect("build-finished", check_output, priority=500)
    return {"parallel_read_safe": True, "parallel_write_safe": True}

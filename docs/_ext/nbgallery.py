"""``nbgallery`` directive: a grid of cards, one per notebook, each with the notebook's last figure.

    ```{nbgallery}
    ../notebooks/01_kinematics
    ../notebooks/03_visualisation = screenshot.png
    ```

A line names a document (relative to the page, as in a toctree); ``= image`` gives a fixed thumbnail (for
notebooks whose output is an HTML viewer, no picture). Otherwise the thumbnail is the last image of the executed
notebook, found when the page is written (all notebooks are executed by then) and copied by Sphinx like any image.
"""

from __future__ import annotations

from docutils import nodes
from sphinx.util import docname_join, logging
from sphinx.util.docutils import SphinxDirective

logger = logging.getLogger(__name__)

CSS = """
.nbgallery { display: grid; grid-template-columns: repeat(auto-fill, minmax(14rem, 1fr)); gap: 1rem; }
.nbgallery-card { border: 1px solid var(--color-background-border); border-radius: .4rem; padding: .5rem; }
.nbgallery-card img { width: 100%; height: 10rem; object-fit: contain; background: white; }
.nbgallery-card p { margin: .4rem 0 0 0; font-weight: 600; }
.nbgallery-card a { text-decoration: none; }
.nbgallery-card p.nbgallery-text { font-weight: 400; font-size: .85em; }
"""


class nbgallery_card(nodes.General, nodes.Element):
    """One card; ``docname`` set, an image child added at read time (fixed) or at write time (auto)."""


class NbGallery(SphinxDirective):
    has_content = True

    def run(self):
        grid = nodes.container(classes=["nbgallery"])
        for line in self.content:
            if not line.strip():
                continue
            target, _, thumb = (part.strip() for part in line.partition("="))
            docname = docname_join(self.env.docname, target)
            card = nbgallery_card(docname=docname, target=target)
            if thumb:
                card += nodes.image(uri=thumb, alt="")  # resolved and copied by Sphinx's image collector
            self.env.note_dependency(target)
            grid += card
        return [grid]


def _last_image(env, docname):
    doctree = env.get_doctree(docname)
    images = list(doctree.findall(nodes.image))
    return images[-1].deepcopy() if images else None


def resolve_cards(app, doctree, fromdocname):
    env = app.env
    for card in list(doctree.findall(nbgallery_card)):
        docname = card["docname"]
        if docname not in env.all_docs:
            logger.warning("nbgallery: no document %r", card["target"], location=card, type="nbgallery")
            card.replace_self([])
            continue
        image = card.children[0] if card.children else _last_image(env, docname)
        title = env.titles[docname].astext()
        uri = app.builder.get_relative_uri(fromdocname, docname)
        box = nodes.container(classes=["nbgallery-card"])
        if image is not None:
            image["alt"] = title
            box += nodes.reference("", "", image, internal=True, refuri=uri)  # a reference holding only an image
        box += nodes.paragraph("", "", nodes.reference("", title, internal=True, refuri=uri))
        card.replace_self(box)


def add_css(app):
    app.add_css_file("nbgallery.css")


def write_css(app, exception):
    if exception is None and app.builder.format == "html":
        from pathlib import Path

        (Path(app.outdir) / "_static" / "nbgallery.css").write_text(CSS, encoding="utf-8")


def setup(app):
    app.add_node(nbgallery_card)
    app.add_directive("nbgallery", NbGallery)
    app.connect("doctree-resolved", resolve_cards)
    app.connect("builder-inited", add_css)
    app.connect("build-finished", write_css, priority=400)
    return {"parallel_read_safe": True, "parallel_write_safe": True}

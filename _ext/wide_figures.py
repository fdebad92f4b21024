"""Wide figures use the margin, as the theme's full-width cells do (a local Sphinx extension).

A figure wider than the text column (most of the book's are 7.5 to 9.4 in at 100 dpi) would be shrunk
to the column's 688 px, and its labels with it. This marks every cell output holding such an image
``full-width``, the theme's own class: at 992 px and wider the output may take 136 % of the column,
and the theme's script hides the page's contents sidebar while it is on screen, so nothing covers
the figure.
"""
from __future__ import annotations

from pathlib import Path

from docutils import nodes

#: Wider than this (px) an image would be shrunk to fit the text column.
COLUMN_PX = 700


def png_width(path: Path) -> int:
    """The pixel width of a PNG file from its header (0 if it is not a readable PNG)."""
    try:
        with open(path, "rb") as f:
            head = f.read(24)
    except OSError:
        return 0
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return 0
    return int.from_bytes(head[16:20], "big")


def _image_file(app, node) -> Path | None:
    for uri in [node.get("uri", "")] + list((node.get("candidates") or {}).values()):
        if not uri:
            continue
        for base in (Path(app.srcdir), Path(app.outdir)):     # an absolute uri replaces the base
            p = base / uri
            if p.is_file():
                return p
    return None


def mark_wide(app, doctree, docname) -> None:
    for image in doctree.findall(nodes.image):
        path = _image_file(app, image)
        if path is None or png_width(path) <= COLUMN_PX:
            continue
        parent = image.parent
        while parent is not None and "cell_output" not in parent.get("classes", []):
            parent = parent.parent
        if parent is not None and "full-width" not in parent["classes"]:
            parent["classes"].append("full-width")


def setup(app):
    app.connect("doctree-resolved", mark_wide)
    return {"parallel_read_safe": True, "parallel_write_safe": True}

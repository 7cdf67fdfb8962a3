"""The interactive design viewer: a winding slider over a precomputed sweep, in one HTML file.

``view_page(design, shapes, target)`` returns the page as a string; ``cr-design view`` solves the
sweep and writes it. [`frames`][cr_design.viewer.frames] holds the data, [`page`][cr_design.viewer.page]
the HTML.
"""

from __future__ import annotations

from cr_design.viewer.frames import default_windings, view_data
from cr_design.viewer.page import render_page


def view_page(design, shapes, target=None, points: int = 6, title: str = "design", path: bool = False) -> str:
    """The viewer page of a sweep's shapes (see [`view_data`][cr_design.viewer.frames.view_data])."""
    return render_page(view_data(design, shapes, target, points, title, path))


__all__ = ["default_windings", "render_page", "view_data", "view_page"]

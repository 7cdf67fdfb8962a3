"""The interactive design viewer: a winding slider over a precomputed sweep, in one HTML file
(a design of several motors: one slider per motor over a grid, [`motors`][cr_design.viewer.motors]).

``view_page(design, shapes, target)`` returns the page as a string; ``cr-design view`` solves the
sweep and writes it. [`frames`][cr_design.viewer.frames] holds the data, [`page`][cr_design.viewer.page]
the HTML.
"""

from __future__ import annotations

from cr_design.viewer.frames import default_windings, view_data
from cr_design.viewer.motors import default_motor_grid, grid_windings, motors_view_data
from cr_design.viewer.page import render_page


def view_page(design, shapes, target=None, points: int = 6, title: str = "design", path: bool = False) -> str:
    """The viewer page of a sweep's shapes (see [`view_data`][cr_design.viewer.frames.view_data])."""
    return render_page(view_data(design, shapes, target, points, title, path))


def motors_view_page(design, shapes, grid, target=None, points: int = 6, title: str = "design") -> str:
    """The viewer page of a design of several motors (see [`motors_view_data`][cr_design.viewer.motors.motors_view_data])."""
    return render_page(motors_view_data(design, shapes, grid, target, points, title))


__all__ = ["default_motor_grid", "default_windings", "grid_windings", "motors_view_data", "motors_view_page",
           "render_page", "view_data", "view_page"]

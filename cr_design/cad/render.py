"""Isometric pictures of the parts and of the assembled robot: matplotlib, no screen needed.

Each solid is meshed coarsely (`RENDER_TOLERANCE_MM`), its triangles shaded by a fixed light
(Lambert) and drawn as one ``Poly3DCollection`` in an orthographic isometric view, so that
matplotlib's depth sort sees every triangle of the scene at once.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.cad.parts import Part

#: Mesh tolerances of the pictures (coarser than the STL files): chordal, mm, and angle, rad.
RENDER_TOLERANCE_MM = 0.05
RENDER_ANGLE_RAD = 0.35
#: Colour of each part in the pictures.
COLOURS = {"rod": "#e8b04a", "disc": "#8c8c8c", "tip_fixture": "#4a7fc1", "base_fixture": "#7fa86a",
           "pulley": "#c15a4a"}
#: Length of a long part's close-up, mm.
DETAIL_MM = 20.0
_LIGHT = np.array([0.35, -0.55, 0.76])
#: Isometric view: elevation and azimuth, degrees.
ISO_VIEW = (35.264, -50.0)


def triangles(solid: Any, location: Any = None, tolerance: float = RENDER_TOLERANCE_MM,
              angle: float = RENDER_ANGLE_RAD) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The solid's triangles (moved by ``location`` if given): vertices (n, 3) mm and faces (m, 3)."""
    shape = solid if location is None else location * solid
    verts, faces = shape.tessellate(tolerance, angle)
    return np.array([[v.X, v.Y, v.Z] for v in verts], dtype=float), np.array(faces, dtype=np.int64).reshape(-1, 3)


def _shade(tris: NDArray[np.float64], colour: str) -> NDArray[np.float64]:
    from matplotlib.colors import to_rgb

    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    light = _LIGHT / np.linalg.norm(_LIGHT)
    k = 0.35 + 0.65 * np.abs(n @ light)  # two-sided: tessellate() does not orient every face outward
    rgb = np.array(to_rgb(colour))
    return np.column_stack([np.clip(k[:, None] * rgb, 0, 1), np.ones(len(k))])


def draw(ax, meshes: Sequence[tuple[NDArray[np.float64], NDArray[np.int64], str]],
         lines: Sequence[tuple[NDArray[np.float64], str]] = ()) -> None:
    """Draw meshes (vertices, faces, colour) and polylines ((n, 3) points, colour) on a 3D axes, isometric."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    tris = np.concatenate([v[f] for v, f, _ in meshes])
    colours = np.concatenate([_shade(v[f], c) for v, f, c in meshes])
    ax.add_collection3d(Poly3DCollection(tris, facecolors=colours, edgecolors=colours, linewidths=0.15))  # no seams
    for pts, c in lines:
        ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], color=c, lw=0.8)
    pts = tris.reshape(-1, 3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, span = (lo + hi) / 2, np.maximum(hi - lo, 1e-3)
    ax.set_xlim(mid[0] - span[0] / 2, mid[0] + span[0] / 2)
    ax.set_ylim(mid[1] - span[1] / 2, mid[1] + span[1] / 2)
    ax.set_zlim(mid[2] - span[2] / 2, mid[2] + span[2] / 2)
    ax.set_box_aspect(tuple(span))
    ax.set_proj_type("ortho")
    ax.view_init(*ISO_VIEW)
    ax.set_axis_off()


def _figure(size: tuple[float, float], rect: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 0.92)):
    """A figure outside pyplot (no backend is chosen or changed; saving it renders with Agg)."""
    import mpl_toolkits.mplot3d  # noqa: F401  (registers the 3d projection)
    from matplotlib.figure import Figure

    fig = Figure(figsize=size)
    ax = fig.add_axes(rect, projection="3d")
    return fig, ax


def part_figure(part: Part):
    """The figure of one part as printed (a matplotlib Figure)."""
    v, f = triangles(part.solid)
    colour = COLOURS.get(part.name, "#888888")
    if part.detail_x_mm is None:
        fig, ax = _figure((6.0, 4.5))
    else:  # a long part: the whole of it above, a close-up of 20 mm around detail_x_mm below
        fig, ax = _figure((8.0, 6.0), (0.0, 0.55, 1.0, 0.37))
        near = np.abs(v[f].mean(axis=1)[:, 0] - part.detail_x_mm) < DETAIL_MM / 2
        draw(fig.add_axes((0.05, 0.0, 0.9, 0.55), projection="3d"), [(v, f[near], colour)])
        fig.text(0.5, 0.52, f"close-up: x = {part.detail_x_mm - DETAIL_MM / 2:g} .. {part.detail_x_mm + DETAIL_MM / 2:g} mm",
                 ha="center", fontsize=8)
    draw(ax, [(v, f, colour)])
    bb = part.solid.bounding_box()
    fig.suptitle(f"{part.name} x {part.quantity}: {bb.size.X:.1f} x {bb.size.Y:.1f} x {bb.size.Z:.1f} mm as printed",
                 fontsize=9)
    return fig


def assembly_figure(parts: Sequence[Part], extras: Sequence[tuple[NDArray[np.float64], str]] = ()):
    """The assembled robot, straight (the clamp frame), with the polylines ``extras`` (the tendons)."""
    meshes = []
    for p in parts:
        for loc in p.placements:
            v, f = triangles(p.solid, loc)
            meshes.append((v, f, COLOURS.get(p.name, "#888888")))
    fig, ax = _figure((11.0, 4.5))
    draw(ax, meshes, extras)
    fig.suptitle("assembly, straight: " + ", ".join(f"{p.name} x {p.quantity}" for p in parts), fontsize=9)
    return fig


def _save(fig, path) -> None:
    fig.savefig(path, dpi=150, format="png", bbox_inches="tight", pad_inches=0.1)


def part_png(part: Part, path) -> None:
    """Write the isometric PNG of one part."""
    _save(part_figure(part), path)


def assembly_png(parts: Sequence[Part], path, extras: Sequence[tuple[NDArray[np.float64], str]] = ()) -> None:
    """Write the isometric PNG of the assembly."""
    _save(assembly_figure(parts, extras), path)

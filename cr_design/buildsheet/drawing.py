"""The 1:1 drawing of a build sheet: SVG written by hand in mm, PDF through matplotlib at true size.

The drawing is a list of primitives in page millimetres (x right, y down, origin top left);
[`to_svg`][cr_design.buildsheet.drawing.to_svg] and [`save_pdf`][cr_design.buildsheet.drawing.save_pdf] only translate them, so both files show the same thing:

- a side view of the straight rod at true scale, the clamp allowance behind s = 0 dashed, each
  disc as a bar (its thickness by 2 x 1.3 R) with its two guide holes at +-R, every crossing hole
  on the rod, the main tendon's path (solid) and the antagonist's (dashed);
- a ruler along the rod, s in mm from the base, with each disc's s and each crossing's s labelled;
- a disc template (the rod hole and the two guide holes);
- a 100 mm scale bar to check the print.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape

from cr_design.buildsheet.sheet import BuildSheet
from cr_design.cad.holes import crossing_segments, guide_holes

#: Page size, mm (A4 landscape, widened for long rods).
PAGE_MM = (297.0, 210.0)
MARGIN_MM = 15.0
SCALE_BAR_MM = 100.0
_PT_PER_MM = 72.0 / 25.4


@dataclass(frozen=True)
class Item:
    """One primitive: ``kind`` is line, rect, circle, polyline or text; geometry in mm."""

    kind: str
    geom: tuple[float, ...]
    cls: str = ""
    stroke: str = "#000000"
    fill: str = "none"
    width: float = 0.25
    dash: bool = False
    text: str = ""
    size: float = 2.5
    anchor: str = "start"


@dataclass(frozen=True)
class Drawing:
    """A page of primitives, mm."""

    width_mm: float
    height_mm: float
    items: tuple[Item, ...]
    rod_x0_mm: float
    """Page x of s = 0 (the clamp face)."""
    rod_y_mm: float
    """Page y of the rod's axis."""


def layout(sheet: BuildSheet) -> Drawing:
    """The drawing of ``sheet`` (positions in page mm; s maps to x = ``rod_x0_mm`` + s)."""
    d, st = sheet.design, sheet.settings
    L, R = d.length_mm, d.discs.radius_mm
    half = 1.3 * R
    width = max(PAGE_MM[0], L + st.clamp_mm + 2 * MARGIN_MM + 10.0)
    height = PAGE_MM[1]
    x0 = MARGIN_MM + st.clamp_mm + 5.0
    y = 30.0 + half + 8.0
    crossing = ", ".join(f"j={j}" for j in crossing_segments(d)) or "none"
    items = [Item("text", (MARGIN_MM, 14.0), text=f"{sheet.name}: L = {L:g} mm, N = {d.n_segments}, crossings {crossing}, "
                  f"R = {R:g} mm, rod {d.rod.diameter_mm:g} mm", size=4.0),
             Item("text", (MARGIN_MM, 20.0), text="1:1 - print at 100 % (no fit to page); the scale bar must measure 100 mm",
                  size=3.0)]
    items += _rod_and_discs(sheet, x0, y, half)
    items += _tendons(sheet, x0, y)
    yr = y + half + 12.0
    items += _ruler(sheet, x0, yr)
    items += _notes(sheet, yr + 26.0)
    items += _template_and_scale(sheet, width, height, half)
    return Drawing(width, height, tuple(items), x0, y)


def _rod_and_discs(sheet: BuildSheet, x0: float, y: float, half: float) -> list[Item]:
    """The clamp, the rod, the discs with their guide holes and labels, the crossing holes."""
    d, st = sheet.design, sheet.settings
    L, R, t, rd = d.length_mm, d.discs.radius_mm, d.discs.thickness_mm, d.rod.diameter_mm
    items = [Item("rect", (x0 - st.clamp_mm, y - rd / 2, st.clamp_mm, rd), cls="clamp", dash=True, width=0.2),
             Item("text", (x0 - st.clamp_mm / 2, y + rd / 2 + 4.0), text="clamp", size=2.0, anchor="middle"),
             Item("rect", (x0, y - rd / 2, L, rd), cls="rod", fill="#dddddd", width=0.3)]
    holes = guide_holes(d)  # +-R; several tendons: one per tendon that reaches the disc
    for k, s in enumerate(sheet.disc_positions_mm):
        x = x0 + s
        items.append(Item("rect", (x - t / 2, y - half, t, 2 * half), cls="disc", fill="#bbbbbb", width=0.2))
        for hy in holes[k]:
            items.append(Item("circle", (x, y - hy, st.hole_diameter_mm / 2), cls="guide-hole", fill="#ffffff",
                              width=0.15))
        items.append(Item("text", (x, y - half - 2.0 - 3.5 * (k % 2)), text=f"D{k}", size=2.5, anchor="middle"))
    for j, s in zip(crossing_segments(d), sheet.crossing_positions_mm):
        items.append(Item("circle", (x0 + s, y, st.hole_diameter_mm / 2), cls="crossing-hole", fill="#ffffff", width=0.2))
    return items


def _tendons(sheet: BuildSheet, x0: float, y: float) -> list[Item]:
    """Both tendons' paths through the guide holes (and the crossing holes), with labels."""
    d = sheet.design
    L, R = d.length_mm, d.discs.radius_mm
    if d.tendons:
        return _routes(sheet, x0, y)
    main, anta = [], []
    sides = sheet.tendon_sides
    pos = sheet.disc_positions_mm
    for n in range(d.n_segments + 1):
        if n >= 1 and n in d.crossings:
            mid = 0.5 * (pos[n - 1] + pos[n])
            main.append((x0 + mid, y))
            anta.append((x0 + mid, y))
        main.append((x0 + pos[n], y - sides[n] * R))
        anta.append((x0 + pos[n], y + sides[n] * R))
    return [Item("polyline", tuple(c for p in main for c in p), cls="tendon-main", stroke="#1f77b4", width=0.35),
            Item("polyline", tuple(c for p in anta for c in p), cls="tendon-antagonist", stroke="#9467bd", width=0.35,
                 dash=True),
            Item("text", (x0 + L + 4.0, y - R + 1.0), text="main (+y)", size=2.2),
            Item("text", (x0 + L + 4.0, y + R + 1.0), text="antagonist", size=2.2)]


def _routes(sheet: BuildSheet, x0: float, y: float) -> list[Item]:
    """Several tendons: each one's path from its base hole through its crossings to its end disc, labelled t0, t1, ..."""
    from cr_design.tendons import route_sides

    d, pos = sheet.design, sheet.disc_positions_mm
    colors = ("#1f77b4", "#9467bd", "#ff7f0e", "#17becf")
    items = []
    for i, r in enumerate(d.routes):
        sides, off = route_sides(r), r.radius_mm
        pts = []
        for n in range(len(sides)):
            if n in r.crossings:
                pts.append((x0 + 0.5 * (pos[n - 1] + pos[n]), y))
            pts.append((x0 + pos[n], y - sides[n] * off))
        items.append(Item("polyline", tuple(c for p in pts for c in p), cls=f"tendon-{i}", stroke=colors[i % 4], width=0.35,
                          dash=i % 2 == 1))
        ex, ey = pts[-1]
        items.append(Item("text", (ex + 2.0, ey + 1.0 + 2.5 * i), text=f"t{i} (motor {r.motor})", size=2.2))
    return items


def _ruler(sheet: BuildSheet, x0: float, yr: float) -> list[Item]:
    """The ruler along the rod: 1 mm ticks, 5 mm longer, 10 mm numbered; disc and crossing s labelled."""
    d = sheet.design
    L = d.length_mm
    items = [Item("line", (x0, yr, x0 + L, yr), cls="ruler", width=0.2)]
    for mm in range(0, int(L) + 1):
        h = 3.0 if mm % 10 == 0 else (2.0 if mm % 5 == 0 else 1.0)
        items.append(Item("line", (x0 + mm, yr, x0 + mm, yr + h), cls="tick", width=0.1))
        if mm % 10 == 0:
            items.append(Item("text", (x0 + mm, yr + 5.5), text=f"{mm}", size=1.8, anchor="middle"))
    for k, s in enumerate(sheet.disc_positions_mm):
        items.append(Item("line", (x0 + s, yr - 8.0, x0 + s, yr), cls="disc-mark", stroke="#d62728", width=0.3))
        items.append(Item("text", (x0 + s, yr + 9.5 + 3.0 * (k % 2)), text=f"D{k} {s:.1f}", size=2.0, anchor="middle"))
    for j, s in zip(crossing_segments(d), sheet.crossing_positions_mm):
        items.append(Item("line", (x0 + s, yr - 8.0, x0 + s, yr), cls="crossing-mark", stroke="#2ca02c", width=0.3,
                          dash=True))
        items.append(Item("text", (x0 + s, yr + 16.0), text=f"hole j={j} {s:.1f}", size=2.0, anchor="middle"))
    items.append(Item("text", (x0 - 2.0, yr + 2.0), text="s (mm)", size=2.0, anchor="end"))
    return items


def _notes(sheet: BuildSheet, yn: float) -> list[Item]:
    """The cut lengths and the windings (pulley turns, encoder counts) as text lines."""
    d, st = sheet.design, sheet.settings
    L, t = d.length_mm, d.discs.thickness_mm
    notes = [f"rod: cut {sheet.rod_cut_mm:.1f} mm (L {L:g} + clamp {st.clamp_mm:g}); discs {d.n_segments + 1} x {t:g} mm, mid-plane at s",
             f"tendons: l0 = {sheet.l0_mm:.1f} mm; cut main {sheet.main_cut_mm:.1f} mm, antagonist {sheet.antagonist_cut_mm:.1f} mm "
             f"(margin {sheet.margin_mm:.1f} mm, see build_sheet.md)"]
    if d.tendons:  # several tendons: each one's cut, and each motor's windings
        from cr_design.buildsheet.routing import motor_windings, tendon_rows

        notes[1:] = ["tendons: " + "; ".join(f"t{t.index} motor {t.motor} l0 {t.l0_mm:.1f}, cut {t.cut_mm:.1f} mm"
                                             for t in tendon_rows(sheet)) + " (see build_sheet.md)"]
        notes += [f"{label}{' ' + target if target else ''}: " + ", ".join(f"motor {m} w = {w:.3f} mm = {sheet.counter(w)} counts"
                                                                          for m, w in enumerate(ws))
                  for label, target, ws in motor_windings(sheet)[:6]]
        return [Item("text", (MARGIN_MM, yn + 5.0 * i), text=text, size=2.8) for i, text in enumerate(notes)]
    notes += [f"{row.label}{' ' + row.target if row.target else ''}: w = {row.winding_mm:.3f} mm = {row.turns:.4f} pulley turns "
              f"= {row.counts} counts (r = {sheet.pulley_radius_mm:g} mm)" for row in sheet.windings[:6]]
    if sheet.parts:
        notes.append("printed parts (see build_sheet.md): " + ", ".join(
            f"{p.name} x {p.quantity}" for p in sheet.parts if p.name != "plate"))
    return [Item("text", (MARGIN_MM, yn + 5.0 * i), text=text, size=2.8) for i, text in enumerate(notes)]


def _template_and_scale(sheet: BuildSheet, width: float, height: float, half: float) -> list[Item]:
    """The disc template and the 100 mm scale bar at the bottom of the page."""
    d, st = sheet.design, sheet.settings
    R, t, rd = d.discs.radius_mm, d.discs.thickness_mm, d.rod.diameter_mm
    yt = height - 35.0
    cx = MARGIN_MM + half
    items = [Item("circle", (cx, yt, half), cls="disc-outline", width=0.25),
             Item("circle", (cx, yt, rd / 2), cls="rod-hole", width=0.2)]
    for hy in sorted({h for holes in guide_holes(d) for h in holes}, reverse=True):  # every hole any disc has
        items.append(Item("circle", (cx, yt - hy, st.hole_diameter_mm / 2), cls="template-hole", width=0.15))
    items.append(Item("text", (cx + half + 3.0, yt - 2.0), text=f"disc template ({d.n_segments + 1} off): rod hole {rd:g} mm,",
                      size=2.5))
    items.append(Item("text", (cx + half + 3.0, yt + 2.0),
                      text=f"guide holes {st.hole_diameter_mm:g} mm at +-{R:g} mm, {t:g} mm thick" if not d.tendons else
                      f"guide holes {st.hole_diameter_mm:g} mm at the offsets of the sheet's disc table (per disc), {t:g} mm thick",
                      size=2.5))
    xb, yb = width - MARGIN_MM - SCALE_BAR_MM, height - 15.0
    items.append(Item("rect", (xb, yb - 2.0, SCALE_BAR_MM, 2.0), cls="scale-bar", width=0.2))
    for i in range(0, 11):
        if i % 2 == 0 and i < 10:
            items.append(Item("rect", (xb + 10.0 * i, yb - 2.0, 10.0, 2.0), cls="scale-fill", fill="#000000", width=0.0))
        items.append(Item("line", (xb + 10.0 * i, yb, xb + 10.0 * i, yb + 1.5), cls="tick", width=0.15))
    items.append(Item("text", (xb + SCALE_BAR_MM / 2, yb + 5.0), text=f"{SCALE_BAR_MM:g} mm", size=2.5, anchor="middle"))
    return items


def _svg_item(it: Item) -> str:
    style = f'stroke="{it.stroke}" stroke-width="{it.width:g}" fill="{it.fill}"' + (' stroke-dasharray="1.5 1"' if it.dash else "")
    cls = f' class="{it.cls}"' if it.cls else ""
    g = it.geom
    if it.kind == "line":
        return f'<line{cls} x1="{g[0]:.3f}" y1="{g[1]:.3f}" x2="{g[2]:.3f}" y2="{g[3]:.3f}" {style}/>'
    if it.kind == "rect":
        return f'<rect{cls} x="{g[0]:.3f}" y="{g[1]:.3f}" width="{g[2]:.3f}" height="{g[3]:.3f}" {style}/>'
    if it.kind == "circle":
        return f'<circle{cls} cx="{g[0]:.3f}" cy="{g[1]:.3f}" r="{g[2]:.3f}" {style}/>'
    if it.kind == "polyline":
        pts = " ".join(f"{g[i]:.3f},{g[i + 1]:.3f}" for i in range(0, len(g), 2))
        return f'<polyline{cls} points="{pts}" {style}/>'
    if it.kind == "text":
        return (f'<text{cls} x="{g[0]:.3f}" y="{g[1]:.3f}" font-size="{it.size:g}" font-family="Helvetica, Arial, sans-serif" '
                f'text-anchor="{it.anchor}" fill="#000000">{escape(it.text)}</text>')
    raise ValueError(f"unknown drawing item {it.kind!r}")


def to_svg(drawing: Drawing) -> str:
    """The SVG text: width and height in mm, a viewBox in mm (one user unit = 1 mm)."""
    w, h = drawing.width_mm, drawing.height_mm
    head = (f'<?xml version="1.0" encoding="UTF-8"?>\n<svg xmlns="http://www.w3.org/2000/svg" version="1.1" '
            f'width="{w:g}mm" height="{h:g}mm" viewBox="0 0 {w:g} {h:g}">')
    body = [f'<rect x="0" y="0" width="{w:g}" height="{h:g}" fill="#ffffff" stroke="none"/>']
    body += [_svg_item(it) for it in drawing.items]
    return "\n".join([head, *body, "</svg>"]) + "\n"


def save_pdf(drawing: Drawing, path: str | Path, fmt: str = "pdf", dpi: float = 200.0) -> None:
    """Write the drawing as a one-page PDF of exactly ``width_mm`` x ``height_mm``.

    ``fmt="png"`` writes a raster preview at ``dpi`` instead (the same page, true size at that dpi).
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    w, h = drawing.width_mm, drawing.height_mm
    fig = plt.figure(figsize=(w / 25.4, h / 25.4))
    try:
        ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.set_xlim(0.0, w)
        ax.set_ylim(h, 0.0)
        ax.axis("off")
        for it in drawing.items:
            g, lw = it.geom, it.width * _PT_PER_MM
            ls = (0, (1.5 / max(it.width, 0.05), 1.0 / max(it.width, 0.05))) if it.dash else "solid"
            fc = "none" if it.fill == "none" else it.fill
            if it.kind == "line":
                ax.plot([g[0], g[2]], [g[1], g[3]], color=it.stroke, lw=lw, ls=ls, solid_capstyle="butt")
            elif it.kind == "rect":
                ax.add_patch(Rectangle((g[0], g[1]), g[2], g[3], ec=it.stroke if lw else "none", fc=fc, lw=lw, ls=ls))
            elif it.kind == "circle":
                ax.add_patch(Circle((g[0], g[1]), g[2], ec=it.stroke, fc=fc, lw=lw))
            elif it.kind == "polyline":
                ax.plot(g[0::2], g[1::2], color=it.stroke, lw=lw, ls=ls)
            elif it.kind == "text":
                ax.text(g[0], g[1], it.text, fontsize=it.size * _PT_PER_MM, ha={"start": "left", "middle": "center",
                        "end": "right"}[it.anchor], va="baseline")
        p = Path(path)
        fig.savefig(p, format=fmt, dpi=dpi)
    finally:
        plt.close(fig)

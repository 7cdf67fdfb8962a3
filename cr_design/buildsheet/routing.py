"""The build sheet of a design of several tendons: each tendon's route, the holes of every disc,
the crossing holes, the pulleys and each motor's windings (Markdown lines for
[`to_markdown`][cr_design.buildsheet.sheet.to_markdown]).

Every tendon starts at its guide hole in the base disc (its side and offset), changes side in
each of its crossing segments through the hole in the rod at the segment's midpoint, and ends
(is knotted) at its end disc: the tip fixture's anchor for the tip, else behind that disc's guide
hole. Each motor has its own pulley; the tendons of one motor are wound together on it. A tendon
is cut l0 (its path on the straight rod) plus the sheet's margin, plus its motor's largest
pay-out (|w| of a winding w < 0), which starts wound on the pulley.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from cr_design.cad.holes import crossing_positions_mm, crossing_segments, guide_holes
from cr_design.tendons import route_length_mm, route_sides

#: The sheet these functions read ([`BuildSheet`][cr_design.buildsheet.sheet.BuildSheet]; not imported
#: here, as the sheet imports this module).
BuildSheet = Any


@dataclass(frozen=True)
class TendonRow:
    """One tendon of the sheet."""

    index: int
    """0-based, as in the design file's ``tendons``."""
    motor: int
    """The motor (and pulley) that winds it."""
    offset_mm: float
    """Signed guide offset at the base, mm (+ on +y)."""
    crossings: tuple[int, ...]
    """Its crossing segments."""
    end_disc: int
    """The disc it ends at."""
    l0_mm: float
    """Its path on the straight rod, base guide hole to its end disc, mm."""
    cut_mm: float
    """Its cut length, mm."""


def _fmt_y(y: float) -> str:
    return f"{y:+g}"


def motor_windings(sheet: BuildSheet) -> list[tuple[str, str | None, tuple[float, ...]]]:
    """(label, target, the K windings to command, mm) per pose (or the design's windings)."""
    d, cmd = sheet.design, sheet.command
    if d.poses:
        return [(f"pose {k}", p.target, tuple(cmd(w) for w in p.windings_mm))
                for k, p in enumerate(d.poses, start=1) if sheet.pose is None or k == sheet.pose]
    return [("design", None, tuple(cmd(w) for w in d.windings_mm))]


def tendon_rows(sheet: BuildSheet) -> list[TendonRow]:
    """Every tendon of the design, with its path and cut length."""
    d = sheet.design
    rows = motor_windings(sheet)
    rows_out = []
    for i, r in enumerate(d.routes):
        payout = max([0.0, *(-ws[r.motor] for _, _, ws in rows)])
        l0 = route_length_mm(d.segments_mm, r)
        rows_out.append(TendonRow(i, r.motor, float(r.offset_mm), tuple(r.crossings), int(r.end_disc), l0,
                                  l0 + sheet.margin_mm + payout))
    return rows_out


def markdown(sheet: BuildSheet) -> list[str]:
    """The Discs, Crossing holes, Tendons and Motors sections of a design with ``tendons``."""
    d, st = sheet.design, sheet.settings
    tendons = tendon_rows(sheet)
    holes = guide_holes(d)
    at: list[dict[float, list[str]]] = [{} for _ in holes]  # disc -> hole y -> the tendons through it
    for t, r in zip(tendons, d.routes):
        for k, side in enumerate(route_sides(r)):
            mark = f"t{t.index}" + (" (ends)" if k == t.end_disc else "")
            at[k].setdefault(round(float(side) * abs(t.offset_mm), 9), []).append(mark)
    lines = ["## Discs", "",
             f"{d.n_segments + 1} discs, {d.discs.thickness_mm:g} mm thick, rod hole {d.rod.diameter_mm:g} mm; guide holes of "
             f"{st.hole_diameter_mm:g} mm in the bending plane at the offsets below (mm from the rod's axis, + on +y), one per "
             "tendon that reaches the disc (tendons at the same offset share a hole; a tendon that ends at a disc is knotted "
             "on its far face beside the hole).", "",
             "| disc | s from base (mm) | guide holes (mm) | tendons through each hole |", "|---:|---:|---|---|"]
    for k, s in enumerate(sheet.disc_positions_mm):
        where = " (base, clamp face)" if k == 0 else (" (tip)" if k == d.n_segments else "")
        ys = ", ".join(_fmt_y(y) for y in holes[k])
        through = "; ".join(f"{_fmt_y(y)}: {', '.join(at[k][y])}" for y in holes[k])
        lines.append(f"| {k}{where} | {s:.1f} | {ys} | {through} |")
    lines += ["", "## Crossing holes", ""]
    segs = crossing_segments(d)
    if segs:
        lines += [f"Drill a {st.hole_diameter_mm:g} mm hole through the rod, across it in the bending plane (along y), at "
                  "the midpoint of each crossing segment; the tendons listed pass through it to the other side.", "",
                  "| segment j | between discs | s from base (mm) | tendons |", "|---:|:---:|---:|---|"]
        for j, s in zip(segs, crossing_positions_mm(d)):
            who = ", ".join(f"t{t.index}" for t in tendons if j in t.crossings)
            lines.append(f"| {j} | {j - 1} and {j} | {s:.1f} | {who} |")
    else:
        lines.append("None: every tendon stays on its side of the rod.")
    r = sheet.pulley_radius_mm
    lines += ["", "## Tendons", "",
              f"Margin on each: lead to its pulley {st.lead_mm:g} + anchoring {st.anchor_mm:g} + {st.wraps:g} turns on the "
              f"pulley {st.wraps * 2 * math.pi * r:.1f} = {sheet.margin_mm:.1f} mm, plus its motor's largest pay-out "
              "(pre-wound on the pulley).", "",
              "| tendon | motor (pulley) | side and offset at the base (mm) | crossings | ends at | l0 (mm) | cut length (mm) |",
              "|---|---:|---:|---|---|---:|---:|"]
    for t in tendons:
        end = f"disc {t.end_disc}" + (" (tip fixture)" if t.end_disc == d.n_segments else " (knot behind its hole)")
        lines.append(f"| t{t.index} | {t.motor} | {_fmt_y(t.offset_mm)} | {', '.join(map(str, t.crossings)) or 'none'} | "
                     f"{end} | {t.l0_mm:.1f} | {t.cut_mm:.1f} |")
    lines += ["", "## Motors", "",
              f"One pulley per motor, r = {r:g} mm, {sheet.counts_per_output_rev:g} encoder counts per pulley turn "
              f"({sheet.calibration_source}; the same for every motor). The tendons of one motor are tied to its pulley "
              "together and wound by the same length. Motor k is the controller's channel k "
              f"(firmware built with MOTORS={d.n_motors}); turns = w / (2 pi r), counts from the straight state (w = 0).", "",
              "| motor | tendons |", "|---:|---|"]
    for m in range(d.n_motors):
        lines.append(f"| {m} | {', '.join(f't{t.index}' for t in tendons if t.motor == m)} |")
    lines += ["", "| winding | target | motor | w (mm) | pulley turns | encoder counts |", "|---|---|---:|---:|---:|---:|"]
    for label, target, ws in motor_windings(sheet):
        for m, w in enumerate(ws):
            lines.append(f"| {label if m == 0 else ''} | {(target or '-') if m == 0 else ''} | {m} | {w:.3f} | "
                         f"{w / (2 * math.pi * r):.4f} | {sheet.counter(w)} |")
    return lines

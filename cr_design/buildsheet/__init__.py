"""The build sheet of a design: ``cr-design build DESIGN.json --out DIR``.

[`cr_design.buildsheet.sheet`][cr_design.buildsheet.sheet] computes what the sheet states ([`BuildSheet`][cr_design.buildsheet.BuildSheet]) and writes its
Markdown; [`cr_design.buildsheet.drawing`][cr_design.buildsheet.drawing] lays out the 1:1 drawing and writes it as SVG and PDF.
[`write_build`][cr_design.buildsheet.write_build] writes the folder.
"""

from __future__ import annotations

import os
from pathlib import Path

from cr_design.buildsheet.sheet import BuildSettings, BuildSheet, build_sheet, to_markdown

#: Files of a build folder.
FILES = ("build_sheet.md", "rod.svg", "rod.pdf", "design.json")
#: What ``--force`` overwrites in a build folder ([`cr_design.io.check_out_dir`][cr_design.io.check_out_dir]'s message).
CONTENTS = "build files"

__all__ = ["BuildSettings", "BuildSheet", "FILES", "build_sheet", "to_markdown", "write_build"]


def write_build(sheet: BuildSheet, out: str | os.PathLike, force: bool = False) -> list[Path]:
    """Write build_sheet.md, rod.svg, rod.pdf and design.json into ``out``.

    Each file is written atomically; other files in the folder are left alone.

    Returns:
        The paths written.
    """

    from cr_design.buildsheet.drawing import layout, save_pdf, to_svg
    from cr_design.io import check_out_dir, design_to_dict, write_file_atomic, write_json, write_text_atomic

    p = check_out_dir(out, force, CONTENTS)
    p.mkdir(parents=True, exist_ok=True)
    drawing = layout(sheet)
    paths = [p / name for name in FILES]
    write_text_atomic(paths[0], to_markdown(sheet))
    write_text_atomic(paths[1], to_svg(drawing))
    write_file_atomic(paths[2], lambda tmp: save_pdf(drawing, tmp))
    write_json(paths[3], {**design_to_dict(sheet.design), "name": sheet.name})
    return paths

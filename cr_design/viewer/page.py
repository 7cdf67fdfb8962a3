"""The design viewer's page: one self-contained HTML file (data, style and script inline).

The page loads nothing: its Content-Security-Policy forbids every fetch, so it opens the same
from a file, an e-mail attachment or a machine without a network.
"""

from __future__ import annotations

import html
import json
from importlib.resources import files
from typing import Any


def _template() -> str:
    return files("cr_design.viewer").joinpath("template.html").read_text(encoding="utf-8")


def _json_for_script(data: dict[str, Any]) -> str:
    """JSON that is safe inside ``<script>``: no ``<``, ``>`` or ``&`` appear literally."""
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def render_page(data: dict[str, Any]) -> str:
    """The HTML page of [`cr_design.viewer.frames.view_data`][cr_design.viewer.frames.view_data]'s dict.

    Raises:
        ValueError: the data holds a NaN or an infinity (JSON cannot carry it).
    """
    return (_template()
            .replace("__TITLE__", html.escape(str(data.get("title", "design"))))
            .replace("__DATA__", _json_for_script(data)))

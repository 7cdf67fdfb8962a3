"""Plotting: reads only result objects (Target, Shape, reports), never runs a model.

matplotlib is imported here, never at package import; the Agg backend is used unless the user
chose another. `save_figure` writes every figure of the package, the command line's and the
studies'.
"""

from __future__ import annotations

import os
from pathlib import Path

#: Resolution of a figure that a command writes (``--plot``, an optimization's shape.png), dots per inch.
CLI_DPI = 150
#: Resolution of a study's figures (the reproduction's report), dots per inch.
STUDY_DPI = 200


def save_figure(fig, path: str | os.PathLike, dpi: int = CLI_DPI, pdf: bool = False, what: str = "--plot") -> Path:
    """Save a matplotlib figure to ``path`` (the format from its suffix) and close it.

    Args:
        fig: the matplotlib figure; closed afterwards, also on an error.
        path: the file to write; its folder is made.
        dpi: resolution of a raster format (PNG, JPEG), dots per inch.
        pdf: also write a vector copy beside it (``path`` with the suffix ``.pdf``).
        what: the option or field that named ``path``, for the error message.

    Returns:
        ``path``.

    Raises:
        InputError: matplotlib cannot write that format (it names ``what`` and the file).
    """
    import matplotlib.pyplot as plt

    from cr_design.errors import InputError

    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    try:
        fig.savefig(p, dpi=dpi, bbox_inches="tight")
        if pdf:
            fig.savefig(p.with_suffix(".pdf"), bbox_inches="tight")
    except ValueError as exc:  # unknown format
        raise InputError(f"{what}: cannot write {str(p)!r}: {exc}") from None
    finally:
        plt.close(fig)
    return p

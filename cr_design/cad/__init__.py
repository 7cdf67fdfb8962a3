"""Printable parts as CAD solids, from any design: ``cr-design build DESIGN --cad``.

- `cr_design.cad.fit`: the fits and clearances (the design file's ``build`` section); light.
- `cr_design.cad.parts`: the rod, the discs, the tip and base fixtures and the pulley as
  build123d solids, each in its print orientation, with its material and its place in the robot.
- `cr_design.cad.export`: STEP, STL and one 3MF print plate, written atomically.
- `cr_design.cad.render`: isometric PNGs of the assembly and of each part (matplotlib).

The CAD library (build123d on OpenCascade) and trimesh come with the ``cad`` extra
(``pip install 'cr-design[cad]'``); nothing here imports them at package import.
"""

from __future__ import annotations

from cr_design.cad.fit import BuildFit
from cr_design.errors import InputError

#: What to tell a user who asks for CAD files without the extra.
INSTALL_HINT = "pip install 'cr-design[cad]'"

__all__ = ["BuildFit", "INSTALL_HINT", "require"]


def require(option: str = "--cad") -> None:
    """Raise a one-line InputError naming ``option`` and the install command unless the CAD libraries import."""
    missing = []
    for name in ("build123d", "trimesh"):
        try:
            __import__(name)
        except ImportError:
            missing.append(name)
    if missing:
        raise InputError(f"{option}: needs {' and '.join(missing)} ({INSTALL_HINT})")

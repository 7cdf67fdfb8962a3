"""Reading and writing designs, shapes and results: JSON with a ``schema_version``.

The only module that touches design and result files; models and optimizers never do I/O.
Writes are atomic (a temporary file renamed into place), so an interrupted write never leaves a
half-written file and never destroys the previous one.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from cr_design.cad.fit import BuildFit, fit_to_dict
from cr_design.design import Design, Discs, Groove, Pose, Rod, Tendon, TendonRoute
from cr_design.errors import InputError
from cr_design.reading import read_json
from cr_design.tendons import MAX_TENDONS

SCHEMA_VERSION = 1
_DESIGN_KEYS = {"schema_version", "rod", "discs", "segments_mm", "crossings", "winding_mm", "poses", "name", "notes", "tendon", "build",
                "tendons", "windings_mm"}
_TENDON_KEYS = {"offset_mm", "crossings", "end_disc", "friction_coefficient", "motor"}


def _check_keys(obj: dict, allowed: set[str], where: str) -> None:
    for key in obj:
        if key not in allowed:
            shown = key if isinstance(key, str) and key.isprintable() and key else repr(key)
            raise InputError(f"{where}{shown}: unknown field; allowed: {', '.join(sorted(allowed))}")


def _sub(cls: type, obj: Any, where: str) -> Any:
    if obj is None:
        return cls()
    if not isinstance(obj, dict):
        raise InputError(f"{where}: expected an object, got {type(obj).__name__}")
    names = {f.name for f in fields(cls)}
    _check_keys(obj, names, where + ".")
    kwargs = dict(obj)
    if cls is Rod and "groove" in kwargs:
        g = kwargs["groove"]
        kwargs["groove"] = None if g in (None, False) else _sub(Groove, {} if g is True else g, "rod.groove")
    return cls(**kwargs)


def design_from_dict(obj: Any) -> Design:
    """Build a Design from the parsed JSON of a design file (see README, "Design files")."""
    if not isinstance(obj, dict):
        raise InputError("design: expected a JSON object at the top level")
    _check_keys(obj, _DESIGN_KEYS, "")
    version = obj.get("schema_version", SCHEMA_VERSION)
    if version != SCHEMA_VERSION:
        raise InputError(f"schema_version: this version of cr-design reads {SCHEMA_VERSION}, got {version!r}")
    if "segments_mm" not in obj:
        raise InputError("segments_mm: required field missing (a list of segment lengths in mm)")
    segs = obj["segments_mm"]
    if not isinstance(segs, list):
        raise InputError(f"segments_mm: expected a list of numbers, got {type(segs).__name__}")
    cross = obj.get("crossings", [])
    if not isinstance(cross, list):
        raise InputError(f"crossings: expected a list of 1-based segment indices, got {type(cross).__name__}")
    poses_raw = obj.get("poses", [])
    if not isinstance(poses_raw, list):
        raise InputError("poses: expected a list of {target, winding_mm} objects")
    tendons = _tendons(obj.get("tendons", []))
    several = len({t.motor for t in tendons}) > 1
    key = "windings_mm" if several else "winding_mm"
    poses = []
    for i, p in enumerate(poses_raw):
        if not isinstance(p, dict) or set(p) != {"target", key}:
            raise InputError(f"poses[{i}]: expected an object with exactly 'target' and '{key}'")
        w = p[key]
        if several and not isinstance(w, list):
            raise InputError(f"poses[{i}].windings_mm: expected a list of windings in mm (one per motor)")
        poses.append(Pose(p["target"], windings_mm=tuple(w)) if several else Pose(p["target"], w))
    if several and "winding_mm" in obj:
        raise InputError("winding_mm: this design has several motors; give windings_mm (one per motor)")
    if not several and "windings_mm" in obj:
        raise InputError("windings_mm: this design has one motor; give winding_mm")
    ws = obj.get("windings_mm", list(poses[0].windings_mm) if poses else [])
    if not isinstance(ws, list):
        raise InputError("windings_mm: expected a list of windings in mm (one per motor)")
    return Design(
        segments_mm=tuple(segs),
        crossings=tuple(cross),
        winding_mm=obj.get("winding_mm", poses[0].winding_mm if poses else 0.0),
        rod=_sub(Rod, obj.get("rod"), "rod"),
        discs=_sub(Discs, obj.get("discs"), "discs"),
        poses=tuple(poses),
        tendon=_sub(Tendon, obj.get("tendon"), "tendon"),
        build=_sub(BuildFit, obj.get("build"), "build"),
        tendons=tendons,
        windings_mm=tuple(ws) if several else (),
    )


def _tendons(raw: Any) -> tuple[TendonRoute, ...]:
    """The ``tendons`` list of a design file; errors name ``tendons[i].field``."""
    if not isinstance(raw, list):
        raise InputError(f"tendons: expected a list of tendon objects, got {type(raw).__name__}")
    if len(raw) > MAX_TENDONS:
        raise InputError(f"tendons: at most {MAX_TENDONS} tendons, got {len(raw)}")
    out = []
    for i, t in enumerate(raw):
        if not isinstance(t, dict):
            raise InputError(f"tendons[{i}]: expected an object, got {type(t).__name__}")
        _check_keys(t, _TENDON_KEYS, f"tendons[{i}].")
        if not isinstance(t.get("crossings", []), list):
            raise InputError(f"tendons[{i}].crossings: expected a list of 1-based segment indices")
        try:
            out.append(TendonRoute(**{k: tuple(v) if k == "crossings" else v for k, v in t.items()}))
        except InputError as exc:
            raise InputError(str(exc).replace("tendons[]", f"tendons[{i}]", 1)) from None
    return tuple(out)


def design_to_dict(design: Design) -> dict[str, Any]:
    """The JSON object of a design file."""
    rod = design.rod
    out: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION,
        "rod": {
            "diameter_mm": rod.diameter_mm,
            "youngs_modulus_MPa": rod.youngs_modulus_MPa,
            "density_g_cm3": rod.density_g_cm3,
        },
        "discs": {
            "radius_mm": design.discs.radius_mm,
            "thickness_mm": design.discs.thickness_mm,
            "mass_g": design.discs.mass_g,
        },
        "segments_mm": [_num(v) for v in design.segments_mm],
        "crossings": list(design.crossings),
    }
    if design.tendons:
        del out["crossings"]
        out["tendons"] = [_tendon_to_dict(t) for t in design.tendons]
    several = design.n_motors > 1
    if several:
        out["windings_mm"] = [_num(w) for w in design.windings_mm]
    else:
        out["winding_mm"] = _num(design.winding_mm)
    if design.discs.rigid:
        out["discs"]["rigid"] = True
    if design.tendon.friction_coefficient != 0.0:
        out["tendon"] = {"friction_coefficient": design.tendon.friction_coefficient}
    if fit_to_dict(design.build):
        out["build"] = fit_to_dict(design.build)
    if rod.groove is not None:
        out["rod"]["groove"] = {"width_mm": rod.groove.width_mm, "depth_mm": rod.groove.depth_mm}
    if design.poses:
        out["poses"] = [
            {"target": p.target, "windings_mm": [_num(w) for w in p.windings_mm]} if several
            else {"target": p.target, "winding_mm": _num(p.winding_mm)}
            for p in design.poses
        ]
    return out


def _tendon_to_dict(t: TendonRoute) -> dict[str, Any]:
    """One entry of ``tendons``: the fields given (``None``: the design's default, left out)."""
    out: dict[str, Any] = {} if t.offset_mm is None else {"offset_mm": _num(t.offset_mm)}
    out["crossings"] = list(t.crossings)
    if t.end_disc is not None:
        out["end_disc"] = t.end_disc
    if t.friction_coefficient is not None:
        out["friction_coefficient"] = t.friction_coefficient
    out["motor"] = t.motor
    return out


def _num(v: float) -> float | int:
    return int(v) if float(v).is_integer() else float(v)


def load_design(path: str | os.PathLike) -> Design:
    """Read and validate a design file. Errors name the file and the field."""
    return _load(path, "design", design_from_dict)


def load_setup(path: str | os.PathLike) -> Any:
    """Read and validate a setup file ([`cr_design.setups`][cr_design.setups]); errors name the file and the field."""
    from cr_design.setups import setup_from_dict

    return _load(path, "--setup", setup_from_dict, "--setup: ")


def _load(path: str | os.PathLike, what: str, from_dict: Callable[[Any], Any], prefix: str = "") -> Any:
    """``from_dict`` of a JSON file's contents; its errors as one InputError naming the file."""
    obj = read_json(path, what)
    try:
        return from_dict(obj)
    except (InputError, TypeError) as exc:  # TypeError: e.g. a wrong argument count from a malformed nested object
        raise InputError(f"{prefix}{Path(path).name}: {exc}") from None


def save_setup(path: str | os.PathLike, setup: Any) -> None:
    """Write a [`cr_design.setups.Setup`][cr_design.setups.Setup] as JSON (atomic)."""
    write_json(path, setup.to_dict())


def _default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(f"not JSON-serializable: {type(o).__name__}")


def _clean(o: Any) -> Any:
    """Replace non-finite floats by None so that the output is strict JSON."""
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, np.ndarray):
        return _clean(o.tolist())
    if isinstance(o, (np.floating, np.integer)):
        return _clean(o.item())
    return o


def dumps(obj: Any, indent: int | None = 2) -> str:
    """Strict JSON text (NaN and inf become null); ``indent=None``: on one line."""
    return json.dumps(_clean(obj), indent=indent, default=_default) + "\n"


def write_text_atomic(path: str | os.PathLike, text: str, fsync: bool = True) -> None:
    """Write text to a file atomically (temporary file in the same folder, then rename).

    ``fsync=False`` leaves the flush to disk to the system: the file still survives the writing
    process being killed at any point, not necessarily a power failure (for files rewritten often).
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600 files; give the usual permissions
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            if fsync:
                os.fsync(fh.fileno())
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def check_out_dir(out: str | os.PathLike, force: bool, contents: str) -> Path:
    """An output folder, checked before anything is written: a file is refused, and so is a non-empty
    folder without ``force`` (the error says to pass --force to overwrite its ``contents``, e.g.
    ``"report"``). Nothing is made or written here.

    Raises:
        InputError: naming ``--out`` and the folder.
    """
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise InputError(f"--out: {str(p)!r} is a file; expected a folder")
    if p.is_dir() and any(p.iterdir()) and not force:
        raise InputError(f"--out: folder {str(p)!r} is not empty; pass --force to overwrite its {contents}")
    return p


def write_file_atomic(path: str | os.PathLike, write: Callable[[str], object]) -> None:
    """Call ``write(tmp)`` to write a temporary file beside ``path`` (same suffix), then give it the
    usual permissions and rename it to ``path``: a reader never sees half a file (for writers that
    take a file name, such as a PDF or CAD exporter).

    Raises:
        OSError: ``write`` wrote an empty file, or the file system refused.
    """
    p = Path(path)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=p.suffix)
    os.close(fd)
    try:
        write(tmp)
        if os.path.getsize(tmp) == 0:
            raise OSError(f"{p.name}: nothing was written")
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600 files
        os.replace(tmp, p)
    finally:
        Path(tmp).unlink(missing_ok=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_json(path: str | os.PathLike, obj: Any) -> None:
    """Write ``obj`` as JSON, atomically; ``path`` of ``-`` writes to stdout."""
    text = dumps(obj)
    if str(path) == "-":
        import sys

        sys.stdout.write(text)
        sys.stdout.flush()
        return
    write_text_atomic(path, text)


def save_design(path: str | os.PathLike, design: Design) -> None:
    """Write a design file."""
    write_json(path, design_to_dict(design))


def shape_to_dict(shape: Any) -> dict[str, Any]:
    """The JSON object of one shape (``cr-design simulate --json``)."""
    out = {
        "model": shape.model,
        "converged": bool(shape.converged),
        "message": shape.message,
        "winding_mm": float(shape.winding_mm),
        "tension_N": float(shape.tension_N),
        "antagonist_tension_N": float(shape.antagonist_tension_N),
        "segment_tensions_N": [float(t) for t in shape.piece_tensions_N],
        "length_mm": shape.length_mm,
        "s_mm": shape.s_mm,
        "x_mm": shape.x_mm,
        "y_mm": shape.y_mm,
        "disc_x_mm": shape.disc_xy_mm[:, 0],
        "disc_y_mm": shape.disc_xy_mm[:, 1],
        "disc_angle_rad": shape.disc_angle_rad,
        "tendon_x_mm": shape.tendon_xy_mm[:, 0],
        "tendon_y_mm": shape.tendon_xy_mm[:, 1],
        "iterations": int(shape.iterations),
        "solve_ms": float(shape.solve_ms),
    }
    if shape.tendon_tensions_N is not None:  # several tendons: each route's tension, pieces and vertices
        out["windings_mm"] = [float(w) for w in shape.design.windings_mm]
        out["tendon_tensions_N"] = [float(t) for t in shape.tendon_tensions_N]
        out["tendon_piece_tensions_N"] = [[float(t) for t in p] for p in shape.tendon_piece_tensions_N or ()]
        out["tendon_vertices_mm"] = [np.asarray(v).tolist() for v in shape.tendon_vertices_mm or ()]
    if shape.info:
        out["info"] = dict(shape.info)
    return out


def data_path(*parts: str) -> Path:
    """Path of a file shipped in data/ (works from a source checkout and from an install).

    An install maps the repository's data/ folder to the package ``cr_design.data``; when
    ``cr_design`` is imported from a source checkout instead (tests run from the repository
    root), that package does not exist and the checkout's data/ folder is used.
    """
    try:
        from importlib.resources import files

        return Path(str(files("cr_design.data").joinpath(*parts)))
    except ModuleNotFoundError:
        return Path(__file__).resolve().parents[1].joinpath("data", *parts)

"""The printed parts: ``cr-design build DESIGN --cad`` and the meshes it writes, measured by slicing.

Every geometric check reads the written STL files (trimesh) and finds the features by cutting the
mesh with planes, never by reading the part's parameters back; the expected values come from the
design (d_n, R, L) and the clamp length. Two negative controls show that the measurements see a
feature moved by 0.02 mm.
"""

from __future__ import annotations

import json
import locale
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import trimesh

from cr_design.cli import main
from cr_design.design import Design, Discs, Groove, Rod
from cr_design.errors import InputError
from cr_design.io import data_path, design_from_dict, design_to_dict, load_design, read_json

SINE = data_path("designs", "table3_sine.json")
CLAMP_MM = 15.0
PARTS = ("rod", "disc", "tip_fixture", "base_fixture", "pulley")
#: Tolerance of the measured positions, mm (the issue's 0.01 mm).
TOL_MM = 0.01
#: The process' locale before any part is written (writing a 3MF must not change it).
LOCALE = locale.setlocale(locale.LC_ALL)


@pytest.fixture(scope="module")
def sine_build(tmp_path_factory):
    out = tmp_path_factory.mktemp("sine") / "build"
    assert main(["build", str(SINE), "--cad", "--out", str(out)]) == 0
    return out


def _mesh(path: Path):
    return trimesh.load(str(path), force="mesh")


def _section(mesh, normal, offset: float) -> np.ndarray:
    """The segments (n, 2, 3) where the plane normal . p = offset cuts the mesh."""
    normal = np.asarray(normal, dtype=float)
    return trimesh.intersections.mesh_plane(mesh, normal, normal * offset)


def _circle(points: np.ndarray) -> tuple[float, float, float]:
    """Least-squares circle (Kasa) through (n, 2) points: centre x, centre y, radius."""
    a = np.column_stack([2 * points, np.ones(len(points))])
    b = (points**2).sum(axis=1)
    (cx, cy, c), *_ = np.linalg.lstsq(a, b, rcond=None)
    return float(cx), float(cy), float(np.sqrt(c + cx**2 + cy**2))


def _loops(segments: np.ndarray) -> list[np.ndarray]:
    """The section's closed curves: the segment endpoints grouped by connection, each (n, 3)."""
    pts = segments.reshape(-1, 3)
    keys = [tuple(k) for k in np.round(pts, 6)]
    parent = list(range(len(pts)))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    first: dict = {}
    for i, k in enumerate(keys):
        j = first.setdefault(k, i)
        parent[find(i)] = find(j)
        if i % 2:
            parent[find(i)] = find(i - 1)
    groups: dict = {}
    for i in range(len(pts)):
        groups.setdefault(find(i), []).append(i)
    return [pts[idx] for idx in groups.values()]


def groove_centres(mesh, radius_mm: float) -> np.ndarray:
    """x of each circumferential groove's centre, found in the cut y ~ 0 through the axis.

    A groove's walls are the vertical pieces of the cut's lower edge (z < r, away from the axial
    groove on top) that end below the axis; the tip's groove runs off the end and has one wall, so
    its centre is that wall plus half the width the other grooves measure.
    """
    seg = _section(mesh, (0, 1, 0), 0.0137)
    vertical = seg[np.abs(seg[:, 0, 0] - seg[:, 1, 0]) < 0.01 * np.abs(seg[:, 0, 2] - seg[:, 1, 2])]
    lower = vertical[vertical[:, :, 2].min(axis=1) < radius_mm]  # pieces of the lower half
    lower = lower[np.argsort(lower[:, 0, 0])]
    groups = np.split(lower, np.flatnonzero(np.diff(lower[:, 0, 0]) > 0.05) + 1)  # pieces of one wall
    xs = np.array([g[:, 0, 0].mean() for g in groups if g[:, :, 2].max() < radius_mm])  # not through the rod
    pairs = xs[: 2 * (len(xs) // 2)].reshape(-1, 2)
    width = float(np.mean(pairs[:, 1] - pairs[:, 0]))
    return np.append(pairs.mean(axis=1), xs[-1] + width / 2) if len(xs) % 2 else pairs.mean(axis=1)


def crossing_axes(mesh, radius_mm: float) -> list[tuple[float, float, float, float]]:
    """Each crossing hole's axis from its circles in two cuts at z = r -+ 1: (x1, y1, x2, y2)."""
    centres = []
    for z in (radius_mm - 1.0, radius_mm + 1.0):
        holes = [p for p in _loops(_section(mesh, (0, 0, 1), z)) if np.abs(p[:, 1]).max() < 1.0]  # inside the rod
        centres.append(sorted(_circle(p[:, :2])[:2] for p in holes))
    return [(a[0], a[1], b[0], b[1]) for a, b in zip(*centres)]


def disc_holes(mesh, z_mm: float) -> tuple[tuple[float, float, float], list[tuple[float, float, float]]]:
    """A flat part's outline circle and every hole's circle (cx, cy, r) in the cut at height z_mm."""
    circles = [_circle(loop[:, :2]) for loop in _loops(_section(mesh, (0, 0, 1), z_mm))]
    circles.sort(key=lambda c: -c[2])
    return circles[0], circles[1:]


# -- the test: cr-design build table3_sine.json --cad -------------------------------

@pytest.mark.parametrize("name", PARTS)
def test_every_part_is_a_watertight_mesh_whose_step_has_its_volume(sine_build, name):
    from build123d import import_step

    mesh = _mesh(sine_build / "cad" / f"{name}.stl")
    assert mesh.is_watertight and mesh.is_winding_consistent
    step = import_step(str(sine_build / "cad" / f"{name}.step")).volume
    assert step == pytest.approx(mesh.volume, rel=0.005)


def test_rod_length_grooves_and_crossing_hole(sine_build):
    design = load_design(SINE)
    mesh = _mesh(sine_build / "cad" / "rod.stl")
    r, L = design.rod.diameter_mm / 2, design.length_mm
    lo, hi = mesh.bounds
    assert hi[0] - lo[0] == pytest.approx(L + CLAMP_MM, abs=TOL_MM)  # L plus the clamp length
    assert lo[0] == pytest.approx(-CLAMP_MM, abs=TOL_MM) and hi[0] == pytest.approx(L, abs=TOL_MM)  # x = s
    np.testing.assert_allclose(groove_centres(mesh, r), np.concatenate([[0.0], np.cumsum(design.segments_mm)]),
                               atol=TOL_MM)
    (axis,) = crossing_axes(mesh, r)
    x1, y1, x2, y2 = axis
    s = np.concatenate([[0.0], np.cumsum(design.segments_mm)])
    j = design.crossings[0]
    midpoint = (s[j - 1] + s[j]) / 2
    # the hole's axis is across the rod (vertical as printed) and meets the centreline (y = 0, z = r) at the midpoint
    assert abs(x2 - x1) < TOL_MM and abs(y2 - y1) < TOL_MM
    assert abs((y1 + y2) / 2) < TOL_MM and (x1 + x2) / 2 == pytest.approx(midpoint, abs=TOL_MM)


def test_disc_guide_holes_sit_at_R(sine_build):
    design = load_design(SINE)
    mesh = _mesh(sine_build / "cad" / "disc.stl")
    (cx, cy, _), holes = disc_holes(mesh, design.discs.thickness_mm / 2 + 0.0137)  # the mid-plane
    centre, *guides = sorted(holes, key=lambda c: np.hypot(c[0] - cx, c[1] - cy))
    assert np.hypot(centre[0] - cx, centre[1] - cy) < TOL_MM  # the rod's hole is concentric with the disc
    assert len(guides) == 2
    for gx, gy, _ in guides:
        assert np.hypot(gx - centre[0], gy - centre[1]) == pytest.approx(design.discs.radius_mm, abs=TOL_MM)
    (ax, ay, _), (bx, by, _) = guides
    assert np.hypot(ax + bx - 2 * centre[0], ay + by - 2 * centre[1]) < TOL_MM  # both sides: opposite each other


def test_sheet_plate_and_pictures(sine_build):
    from PIL import Image

    md = (sine_build / "build_sheet.md").read_text()
    md = md.split("## Printed parts")[1]
    for name, copies, material in (("rod", 1, "TPU 95A"), ("disc", 7, "Onyx"), ("pulley", 1, "PLA")):
        row = next(line for line in md.splitlines() if line.startswith(f"| {name} |"))
        assert f"| {copies} |" in row and material in row and f"cad/{name}.stl" in row and "no supports" in row
    assert locale.setlocale(locale.LC_ALL) == LOCALE  # lib3mf's "C" locale would make text I/O ASCII
    with zipfile.ZipFile(sine_build / "cad" / "plate.3mf") as z:
        model = z.read("3D/3dmodel.model").decode()
    assert model.count("<item ") == 1 + 7 + 1 + 1 + 1  # every copy on the plate
    assert model.count('name="disc ') == 7 and model.count('name="rod ') == 1
    for name in (*PARTS, "assembly"):
        img = np.asarray(Image.open(sine_build / "cad" / f"{name}.png").convert("RGB"), dtype=float)
        assert (img.min(axis=2) < 200).mean() > 0.01, name  # not blank: a part was drawn


# -- the measurements can fail: a feature moved by 0.02 mm is seen --------------------------

def test_measurements_see_a_shifted_groove_and_hole(tmp_path):
    from build123d import export_stl

    from cr_design.cad.parts import make_parts

    design = load_design(SINE)
    d = list(design.segments_mm)
    d[0] += 0.02
    d[-1] -= 0.02
    moved = Design(tuple(d), crossings=design.crossings, discs=Discs(radius_mm=10.02))
    rod, disc = make_parts(moved, CLAMP_MM)[:2]
    export_stl(rod.solid, str(tmp_path / "rod.stl"), tolerance=0.005)
    found = groove_centres(_mesh(tmp_path / "rod.stl"), 2.0)
    assert found[1] - 45.0 == pytest.approx(0.02, abs=0.002)
    export_stl(disc.solid, str(tmp_path / "disc.stl"), tolerance=0.005)
    _, holes = disc_holes(_mesh(tmp_path / "disc.stl"), 1.5137)
    assert max(np.hypot(h[0], h[1]) for h in holes) == pytest.approx(10.02, abs=0.002)


# -- a grooved rod, other formats; bad input ------------------------------------------------

def test_grooved_design_keys_its_discs_and_formats(tmp_path, capsys):
    design = load_design(data_path("designs", "table4_b0606.json"))
    grooved = design_to_dict(Design(design.segments_mm, design.crossings, design.winding_mm, rod=Rod(groove=Groove())))
    path = tmp_path / "grooved.json"
    path.write_text(json.dumps(grooved))
    out = tmp_path / "b"
    assert main(["build", str(path), "--cad", "--format", "stl", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert sum(line.startswith("cad: ") for line in err.splitlines()) == len(PARTS) + 1  # a line per part
    assert not list((out / "cad").glob("*.step")) and not (out / "cad" / "plate.3mf").exists()
    rod = _mesh(out / "cad" / "rod.stl")
    assert rod.is_watertight
    np.testing.assert_allclose(groove_centres(rod, 2.0), np.concatenate([[0.0], np.cumsum(design.segments_mm)]),
                               atol=TOL_MM)
    assert len(crossing_axes(rod, 2.0)) == 2
    top = _section(rod, (0, 1, 0), 0.0137)[:, :, 2].max()  # the axial groove's floor, up as printed
    assert top == pytest.approx(4.0 - 0.4, abs=TOL_MM)
    disc = _mesh(out / "cad" / "disc.stl")
    assert disc.is_watertight
    # the key reaches into the centre hole, 0.4 mm (the groove's depth) minus the clearance beyond its rim
    loops = _loops(_section(disc, (0, 0, 1), 1.5137))
    centre = min(loops, key=lambda p: np.abs(p[:, :2]).max())
    radii = np.hypot(centre[:, 0], centre[:, 1])
    assert radii.max() - radii.min() == pytest.approx(0.4 + 0.05 - 0.1, abs=TOL_MM)
    assert "its key in the rod's 1.3 x 0.4 mm axial groove" in (out / "build_sheet.md").read_text()


@pytest.mark.parametrize("field, value, message", [
    ("hole_clearance_mm", -0.1, "build.hole_clearance_mm: must be in 0..1 mm, got -0.1"),
    ("rod_fit_mm", 2, "build.rod_fit_mm: must be in -0.5..0.5 mm, got 2"),
    ("tendon_diameter_mm", "thick", "build.tendon_diameter_mm: expected a number, got 'thick'"),
    ("disc_groove_depth_mm", 1.2, "build.disc_groove_depth_mm: must be < 1.2 mm"),
    ("motor_shaft_flat_mm", 1.5, "build.motor_shaft_flat_mm: must be < half the shaft diameter"),
    ("shaft", 3, "build.shaft: unknown field"),
])
def test_bad_build_values_are_refused_and_nothing_is_lost(tmp_path, capsys, field, value, message):
    obj = read_json(SINE)
    obj["build"] = {field: value}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(obj))
    out = tmp_path / "out"
    out.mkdir()
    (out / "build_sheet.md").write_text("mine")
    assert main(["build", str(path), "--cad", "--out", str(out), "--force"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert [p.name for p in out.iterdir()] == ["build_sheet.md"] and (out / "build_sheet.md").read_text() == "mine"


def test_build_section_round_trips_and_old_files_are_unchanged():
    for path in sorted(data_path("designs").glob("*.json")):
        obj = read_json(path)
        assert "build" not in design_to_dict(design_from_dict(obj))
    obj = {**read_json(SINE), "build": {"hole_clearance_mm": 0.3, "tendon_diameter_mm": 0.4}}
    design = design_from_dict(obj)
    assert design.build.hole_clearance_mm == 0.3 and design.build.tendon_hole_mm == pytest.approx(0.9)
    assert design_to_dict(design)["build"] == {"hole_clearance_mm": 0.3, "tendon_diameter_mm": 0.4}
    assert design_from_dict(design_to_dict(design)) == design


def test_short_segments_cannot_be_printed():
    from cr_design.cad.parts import check_buildable

    with pytest.raises(InputError, match=r"segments_mm\[1\]: printed discs of 3 mm need segments >= 4.2 mm"):
        check_buildable(Design((50.0, 4.0, 50.0)))
    with pytest.raises(InputError, match=r"segments_mm\[1\]: .*>= 4.8 mm \(grooves of 3.2 mm and a crossing hole\)"):
        check_buildable(Design((50.0, 4.5, 50.0), crossings=(2,)))
    check_buildable(Design((50.0, 5.0, 50.0), crossings=(2,)))  # the optimizer's shortest segment builds


def test_without_the_cad_extra_cad_says_how_to_install(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "build123d", None)  # import build123d now raises ImportError
    out = tmp_path / "none"
    assert main(["build", str(SINE), "--cad", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--cad: needs build123d (pip install 'cr-design[cad]')" in err and err.count("\n") == 1
    assert not out.exists()
    assert main(["build", str(SINE), "--format", "stl", "--out", str(out)]) == 2
    assert "--format: needs --cad" in capsys.readouterr().err
    assert main(["build", str(SINE), "--cad", "--format", "obj", "--out", str(out)]) == 2
    assert "--format: expected a comma-separated list of step, stl, 3mf, got 'obj'" in capsys.readouterr().err


def test_fixtures_and_pulley_line_up_with_the_rod(sine_build, tmp_path):
    from build123d import export_stl

    from cr_design.cad.parts import make_parts

    design = load_design(SINE)
    R, t = design.discs.radius_mm, design.discs.thickness_mm
    # tip fixture: an anchor hole behind each guide hole, at R from the plug's axis (cut through the flange)
    (cx, cy, _), holes = disc_holes(_mesh(sine_build / "cad" / "tip_fixture.stl"), 1.9137)  # above the counterbores
    assert sorted(round(float(np.hypot(h[0] - cx, h[1] - cy)), 2) for h in holes) == [R, R]
    # base fixture: in a cut across its clamp block the tendon channels sit at +-R beside the rod's bore, level with it
    base = _mesh(sine_build / "cad" / "base_fixture.stl")
    circles = [_circle(loop[:, 1:]) for loop in _loops(_section(base, (1, 0, 0), -t / 2 - 5.0137))]
    bore = min(circles, key=lambda c: abs(c[2] - 2.1))
    channels = sorted((c for c in circles if c[2] < 1.0), key=lambda c: c[0])
    assert bore[2] == pytest.approx(2.1, abs=TOL_MM)  # the rod's diameter plus the hole clearance
    assert [round(c[0] - bore[0], 2) for c in channels] == [-R, R]
    assert all(abs(c[1] - bore[1]) < TOL_MM for c in channels)
    # pulley: the tendon's centre winds at the calibration's radius (core = r - tendon / 2), as the sheet's turns assume
    pulley = next(p for p in make_parts(design, CLAMP_MM, pulley_radius_mm=8.0) if p.name == "pulley")
    export_stl(pulley.solid, str(tmp_path / "pulley.stl"), tolerance=0.005)
    core = max(_loops(_section(_mesh(tmp_path / "pulley.stl"), (0, 0, 1), 1.3137)), key=lambda p: np.ptp(p[:, 0]))
    assert _circle(core[:, :2])[2] + design.build.tendon_diameter_mm / 2 == pytest.approx(8.0, abs=TOL_MM)

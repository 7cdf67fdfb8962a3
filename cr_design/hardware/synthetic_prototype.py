"""A synthetic prototype that is not our model: hidden friction, rigid discs, build tolerances, camera noise.

"Truth mode" of the emulator ([`cr_design.hardware.emulator`][cr_design.hardware.emulator]) and of the photo renderer
([`cr_design.measure.render`][cr_design.measure.render]): a `Prototype` is a nominal design as it might come out
of the workshop. From a seed it draws, once, a hidden tendon friction coefficient mu_true (unless
given), each segment length d_n +- 0.3 mm, the guide-hole offset R +- 0.2 mm and the rod's modulus
E +- 10 % (uniform), and builds it with rigid discs; optionally the tendon also winds in with an
offset and a scale (slack, pulley radius). Its shape at a winding follows its history: the moves
since it was last straight are replayed as one sweep of the reduced model (wind branch up,
release branch down, stick after a reversal), so the prototype has hysteresis. Its photos are rendered with camera
noise (roll, scale and image noise, seeded per shot), then measured like any photo
([`cr_design.measure.photo`][cr_design.measure.photo]). Nothing of the hidden truth leaks into the measurement path;
`Prototype.truth` states it for checking afterwards.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from cr_design.design import MAX_FRICTION_COEFFICIENT, Design, Tendon
from cr_design.errors import InputError


@dataclass(frozen=True)
class TruthSettings:
    """How the synthetic prototype differs from its nominal design (all seeded)."""

    friction_coefficient: float | None = None
    """mu_true; None draws it uniformly from ``friction_range`` (hidden)."""
    friction_range: tuple[float, float] = (0.1, 0.3)
    """Range of a drawn mu_true."""
    rigid_discs: bool = True
    """Whether the built discs hold the rod rigid over their thickness."""
    segment_tolerance_mm: float = 0.3
    """Each d_n is off by up to this much (uniform), mm."""
    radius_tolerance_mm: float = 0.2
    """R is off by up to this much (uniform), mm."""
    modulus_tolerance: float = 0.10
    """E is off by up to this fraction (uniform)."""
    winding_offset_mm: float = 0.0
    """The prototype's effective winding at a commanded 0, mm."""
    winding_scale: float = 1.0
    """Effective winding per commanded winding."""
    gravity: bool = False
    """Whether the prototype bends under its weight (in a vertical plane)."""
    sweep_step_mm: float = 2.0
    """Largest winding step of the sweep that follows a move, mm."""
    resolution_mm: float | None = None
    """Station spacing of the model that simulates the prototype, mm (None: the reduced default)."""
    noise_std: float = 4.0
    """Camera: image noise, 8-bit grey levels."""
    blur_px: float = 1.0
    """Camera: blur radius, px."""
    px_per_mm: float = 3.0
    """Camera: nominal image scale, px/mm (each shot is off by up to 3 %)."""
    roll_deg: float = 3.0
    """Camera: each shot's roll is drawn from +-this, degrees."""
    seed: int = 0
    """Seed of the build tolerances, mu_true and the camera."""

    def __post_init__(self) -> None:
        for name in ("segment_tolerance_mm", "radius_tolerance_mm", "modulus_tolerance", "noise_std", "blur_px",
                     "roll_deg"):
            v = getattr(self, name)
            if not math.isfinite(v) or v < 0:
                raise InputError(f"truth.{name}: must be a finite number >= 0, got {v!r}")
        if self.modulus_tolerance >= 1:
            raise InputError(f"truth.modulus_tolerance: must be < 1, got {self.modulus_tolerance:g}")
        lo, hi = self.friction_range
        if not 0 <= lo <= hi <= MAX_FRICTION_COEFFICIENT:
            raise InputError(f"truth.friction_range: expected 0 <= low <= high <= 1, got {self.friction_range!r}")
        if self.friction_coefficient is not None:
            Tendon(self.friction_coefficient)  # validates 0..1
        for name in ("winding_scale", "sweep_step_mm", "px_per_mm"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0:
                raise InputError(f"truth.{name}: must be a finite number > 0, got {v!r}")
        if not math.isfinite(self.winding_offset_mm):
            raise InputError("truth.winding_offset_mm: must be finite")


def build_prototype(nominal: Design, settings: TruthSettings = TruthSettings()) -> Design:
    """The design as built: the hidden mu_true, tolerances and rigid discs drawn from ``settings.seed``."""
    rng = np.random.default_rng([settings.seed, 15])
    st = settings
    mu = st.friction_coefficient if st.friction_coefficient is not None else float(rng.uniform(*st.friction_range))
    segs = np.asarray(nominal.segments_mm) + rng.uniform(-1.0, 1.0, nominal.n_segments) * st.segment_tolerance_mm
    radius = nominal.discs.radius_mm + float(rng.uniform(-1.0, 1.0)) * st.radius_tolerance_mm
    modulus = nominal.rod.youngs_modulus_MPa * (1.0 + float(rng.uniform(-1.0, 1.0)) * st.modulus_tolerance)
    return replace(nominal, segments_mm=tuple(float(v) for v in segs), winding_mm=0.0, poses=(),
                   rod=replace(nominal.rod, youngs_modulus_MPa=modulus),
                   discs=replace(nominal.discs, radius_mm=radius, rigid=st.rigid_discs),
                   tendon=replace(nominal.tendon, friction_coefficient=mu))


@dataclass(eq=False)
class Prototype:
    """The synthetic prototype of one nominal design: its hidden build and its winding history.

    Args:
        nominal: the design that was meant to be built.
        settings: tolerances, friction, camera.
    """

    nominal: Design
    settings: TruthSettings = field(default_factory=TruthSettings)

    def __post_init__(self) -> None:
        self.built = build_prototype(self.nominal, self.settings)
        self._model = None
        self.winding_mm = 0.0
        """The last commanded winding it settled at, mm."""
        self.direction = "wind"
        """The direction of its last move."""
        self.shape = None
        """Its current Shape (None before the first move)."""
        self.shots = 0
        self._path = [0.0]  # effective windings since it was last straight

    def _solver(self):
        if self._model is None:
            from cr_design.models import get_model

            kw = {"gravity": self.settings.gravity}
            if self.settings.resolution_mm is not None:
                kw["resolution_mm"] = self.settings.resolution_mm
            self._model = get_model("reduced", **kw)
        return self._model

    def effective_winding_mm(self, commanded_mm: float) -> float:
        """The tendon length really wound in at a commanded winding, mm."""
        return self.settings.winding_offset_mm + self.settings.winding_scale * commanded_mm

    def move_to(self, commanded_mm: float):
        """Wind (or release) to a commanded winding and settle; returns the new Shape."""
        return self.follow([commanded_mm])[-1]

    def follow(self, commanded_mm: list[float]) -> list:
        """Move through several commanded windings in turn; returns the Shape settled at each.

        The prototype's state depends on its whole history since it was last straight (w = 0):
        the history is replayed as one sweep of the reduced model from the straight rod, in steps
        of at most ``sweep_step_mm``, winding up on the wind branch, releasing on the release
        branch, the tendon sticking after each reversal until a guide reaches its slip bound.
        """
        out: list = []
        pending: list[int] = []  # indices into self._path of the windings not yet solved

        def solve_path() -> None:
            if pending:
                shapes = _sweep(self._solver(), self.built, np.asarray(self._path), "wind")
                out.extend(shapes[i] for i in pending)
                pending.clear()

        for c in commanded_mm:
            w = self.effective_winding_mm(float(c))
            self.built.check_winding(w, field_name="prototype winding")
            prev = self._path[-1]
            if w != prev:
                self.direction = "wind" if abs(w) > abs(prev) else "release"
            if w == 0.0:
                solve_path()
                self._path = [0.0]
                out.append(_sweep(self._solver(), self.built, np.zeros(1), "wind")[0])
                continue
            n = max(1, int(math.ceil(abs(w - prev) / self.settings.sweep_step_mm)))
            self._path.extend(np.linspace(prev, w, n + 1)[1:].tolist())
            pending.append(len(self._path) - 1)
        solve_path()
        self.winding_mm, self.shape = float(commanded_mm[-1]), out[-1]
        return out

    def photograph(self, points: int, shot: int | None = None):
        """A photo ([`cr_design.measure.render.Photo`][cr_design.measure.render.Photo]) of the current shape with M markers at
        the nominal arc lengths s_m = m L / (M + 1), with this shot's camera noise."""
        from cr_design.measure.render import RenderSettings, render_markers_at

        if self.shape is None:
            self.move_to(self.winding_mm)
        if not self.shape.converged:
            raise InputError(f"prototype: its shape did not converge at w = {self.winding_mm:g} mm: {self.shape.message}")
        shot = self.shots if shot is None else shot
        self.shots += 1
        rng = np.random.default_rng([self.settings.seed, 77, shot])
        st = self.settings
        cam = RenderSettings(px_per_mm=st.px_per_mm * (1.0 + 0.03 * float(rng.uniform(-1, 1))),
                             rotation_deg=st.roll_deg * float(rng.uniform(-1, 1)), blur_px=st.blur_px,
                             noise_std=st.noise_std, seed=int(rng.integers(2**31)))
        return render_markers_at(self.shape, self.nominal.length_mm, points, cam)

    def truth(self) -> dict:
        """The hidden truth, for checking a calibration afterwards (never used to measure)."""
        b, st = self.built, self.settings
        return {"friction_coefficient": b.tendon.friction_coefficient, "segments_mm": list(b.segments_mm),
                "radius_mm": b.discs.radius_mm, "youngs_modulus_MPa": b.rod.youngs_modulus_MPa,
                "rigid_discs": b.discs.rigid, "winding_offset_mm": st.winding_offset_mm,
                "winding_scale": st.winding_scale, "gravity": st.gravity, "seed": st.seed}


def _sweep(model, design: Design, windings_mm, direction: str):
    """The model's sweep from ``direction``'s branch (the agreed API: ``sweep(..., direction=)``)."""
    return model.sweep(design, windings_mm, direction=direction)

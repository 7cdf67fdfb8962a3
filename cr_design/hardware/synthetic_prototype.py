"""A synthetic prototype that is not our model: hidden friction, rigid discs, build tolerances, structural
differences, camera noise.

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

Structural differences (off by default; `STRUCTURAL` is the set the sim-to-real study turns on):
differences that no parameter of the design model can absorb, each drawn from the seed and hidden.

- Friction per guide hole (``guide_friction_spread``): each hole (each inner disc's guide hole,
  both faces of a rigid disc alike, and each crossing hole through the rod) has its own
  coefficient mu_true (1 + spread u), u uniform in [-1, 1] (the printed holes differ in finish);
  the truth model takes it per guide point
  ([`ReducedConfig.guide_friction_factors`][cr_design.models.reduced.config.ReducedConfig.guide_friction_factors]).
- An elastic tendon (``tendon_stiffness_N_mm``): the tendon stretches, tension k (path - (l0 - w))
  (the reduced model's spring tendon), k drawn within +-``tendon_stiffness_tolerance`` of the
  nominal value. The paper's k_L,t = 20 N/mm stretches 0.03 mm at the circle's 0.5 N: invisible; a
  0.3 mm nylon monofilament (EA about 180 N) over its 180 mm of free length is about 1 N/mm.
- Disc clearance on the rod (``disc_clearance_mm``, the diametral clearance of a disc's bore
  on the rod, each disc's drawn uniformly in [0, c]): a disc with clearance c_n of thickness t
  can tilt on the rod by alpha_n = c_n / t, and slide across it by c_n / 2. While the tendon is
  wound in, friction leaves each hole's base-side piece the tighter one, so the tendon's pull on
  the hole has a component toward the base that tilts the disc until its bore bears on the rod:
  the hole sits R sin(alpha_n) (about R alpha_n) nearer the base (and R (1 - cos alpha_n), below
  0.01 mm, nearer the rod: left out). The prototype's disc n (1..N; the base disc is held by the
  clamp) is built with its hole there: its station moved by R alpha_n toward the base (d_n
  shorter, d_{n+1} longer; at the tip d_N shorter), its rigid span with it. The disc stays seated
  so when the tendon is released (its play is taken up once; a release does not re-seat it). The
  pull's component across the rod (toward the side the rod bends to) slides each disc out by
  c_n / 2: one R per design, so R grows by the mean of c_n / 2 (its spread of +-c / 4 between the
  discs is left out).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from cr_design.design import MAX_FRICTION_COEFFICIENT, Design, Tendon
from cr_design.errors import InputError

#: The structural differences the sim-to-real study turns on (`TruthSettings` fields), with their magnitudes.
STRUCTURAL = {"guide_friction_spread": 0.3, "tendon_stiffness_N_mm": 1.0, "tendon_stiffness_tolerance": 0.25,
              "disc_clearance_mm": 0.1}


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
    guide_friction_spread: float = 0.0
    """Structural: each guide hole's friction coefficient is mu_true (1 + spread u), u uniform in [-1, 1]."""
    tendon_stiffness_N_mm: float | None = None
    """Structural: the tendon's nominal stiffness k, N/mm (None: inextensible)."""
    tendon_stiffness_tolerance: float = 0.0
    """Structural: the built k is off its nominal value by up to this fraction (uniform)."""
    disc_clearance_mm: float = 0.0
    """Structural: largest diametral clearance of a disc's bore on the rod, mm (each disc's uniform in [0, c])."""
    seed: int = 0
    """Seed of the build tolerances, mu_true, the structural differences and the camera."""

    @property
    def structural(self) -> bool:
        """Whether any structural difference is on."""
        return self.guide_friction_spread > 0 or self.tendon_stiffness_N_mm is not None or self.disc_clearance_mm > 0

    def __post_init__(self) -> None:
        for name in ("segment_tolerance_mm", "radius_tolerance_mm", "modulus_tolerance", "noise_std", "blur_px",
                     "roll_deg", "guide_friction_spread", "tendon_stiffness_tolerance", "disc_clearance_mm"):
            v = getattr(self, name)
            if not math.isfinite(v) or v < 0:
                raise InputError(f"truth.{name}: must be a finite number >= 0, got {v!r}")
        for name in ("modulus_tolerance", "guide_friction_spread", "tendon_stiffness_tolerance"):
            if getattr(self, name) >= 1:
                raise InputError(f"truth.{name}: must be < 1, got {getattr(self, name):g}")
        if self.disc_clearance_mm >= 1:
            raise InputError(f"truth.disc_clearance_mm: must be < 1 mm, got {self.disc_clearance_mm:g}")
        k = self.tendon_stiffness_N_mm
        if k is not None and (isinstance(k, bool) or not isinstance(k, (int, float)) or not math.isfinite(k) or k <= 0):
            raise InputError(f"truth.tendon_stiffness_N_mm: must be a finite number > 0 or None, got {k!r}")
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
    """The design as built: the hidden mu_true, tolerances and rigid discs drawn from ``settings.seed``,
    with the discs seated in their clearance (`structure`; the per-hole friction and the tendon's
    stiffness are the truth model's, `truth_model_config`)."""
    rng = np.random.default_rng([settings.seed, 15])
    st = settings
    mu = st.friction_coefficient if st.friction_coefficient is not None else float(rng.uniform(*st.friction_range))
    segs = np.asarray(nominal.segments_mm) + rng.uniform(-1.0, 1.0, nominal.n_segments) * st.segment_tolerance_mm
    radius = nominal.discs.radius_mm + float(rng.uniform(-1.0, 1.0)) * st.radius_tolerance_mm
    modulus = nominal.rod.youngs_modulus_MPa * (1.0 + float(rng.uniform(-1.0, 1.0)) * st.modulus_tolerance)
    if st.disc_clearance_mm > 0:
        seat = structure(nominal, st)
        shift = radius * np.sin(np.asarray(seat["disc_tilt_rad"]))  # each disc's hole toward the base, (N,)
        segs = segs - shift + np.concatenate([[0.0], shift[:-1]])
        radius += float(np.mean(seat["disc_clearance_mm"])) / 2
    return replace(nominal, segments_mm=tuple(float(v) for v in segs), winding_mm=0.0, poses=(),
                   rod=replace(nominal.rod, youngs_modulus_MPa=modulus),
                   discs=replace(nominal.discs, radius_mm=radius, rigid=st.rigid_discs),
                   tendon=replace(nominal.tendon, friction_coefficient=mu))


def structure(nominal: Design, settings: TruthSettings) -> dict:
    """The structural differences drawn from ``settings.seed`` (a stream of their own: the tolerances
    and mu_true of a seed are the same with them on or off).

    Returns:
        ``hole_friction_factors`` ({"disc n" or "crossing j": f}, each hole's mu over mu_true),
        ``tendon_stiffness_N_mm`` (None: inextensible), ``disc_clearance_mm`` and ``disc_tilt_rad``
        (discs 1..N, shape (N,) each).
    """
    st = settings
    rng = np.random.default_rng([st.seed, 16])
    n = nominal.n_segments
    holes = [f"disc {k}" for k in range(1, n)] + [f"crossing {j}" for j in nominal.crossings]
    factors = 1.0 + st.guide_friction_spread * rng.uniform(-1.0, 1.0, len(holes))
    k_scale = 1.0 + st.tendon_stiffness_tolerance * float(rng.uniform(-1.0, 1.0))
    clearance = st.disc_clearance_mm * rng.uniform(0.0, 1.0, n)
    thickness = nominal.discs.thickness_mm
    return {"hole_friction_factors": {h: float(f) for h, f in zip(holes, factors)},
            "tendon_stiffness_N_mm": None if st.tendon_stiffness_N_mm is None else st.tendon_stiffness_N_mm * k_scale,
            "disc_clearance_mm": clearance.tolist(),
            "disc_tilt_rad": (np.arctan(clearance / thickness) if thickness > 0 else np.zeros(n)).tolist()}


def truth_model_config(built: Design, nominal: Design, settings: TruthSettings) -> dict:
    """The truth model's `ReducedConfig` fields: gravity, the station spacing and the structural
    differences that live in the model (the per-guide friction factors, the spring tendon)."""
    from cr_design.models.reduced.topology import guide_holes

    kw: dict = {"gravity": settings.gravity}
    if settings.resolution_mm is not None:
        kw["resolution_mm"] = settings.resolution_mm
    seat = structure(nominal, settings)
    if settings.guide_friction_spread > 0:
        f = seat["hole_friction_factors"]
        kw["guide_friction_factors"] = tuple(f[f"{kind} {k}"]
                                             for kind, k in guide_holes(built.n_segments, built.crossings,
                                                                        built.discs.rigid))
    if seat["tendon_stiffness_N_mm"] is not None:
        kw["tendon"], kw["tendon_stiffness_N_mm"] = "spring", seat["tendon_stiffness_N_mm"]
    return kw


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

            self._model = get_model("reduced", **truth_model_config(self.built, self.nominal, self.settings))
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
                "winding_scale": st.winding_scale, "gravity": st.gravity, "seed": st.seed,
                "structural": structure(self.nominal, st) if st.structural else None}


def _sweep(model, design: Design, windings_mm, direction: str):
    """The model's sweep from ``direction``'s branch (the agreed API: ``sweep(..., direction=)``), on the
    batched solver where it covers the sweep (`cr_design.models.batch.shapes.sweep_or_model`: the same
    Shapes; rigid discs, the per-hole friction and the spring tendon included, gravity not)."""
    from cr_design.models.batch.shapes import sweep_or_model

    return sweep_or_model(model, design, windings_mm, direction)

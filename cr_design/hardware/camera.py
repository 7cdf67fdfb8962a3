"""The emulator's camera: photographs the synthetic prototype
(`cr_design.hardware.synthetic_prototype`) whenever the motor has settled at a new position.

Attached to an [`Emulator`][cr_design.hardware.emulator.Emulator] (``hw emulate --prototype DESIGN
--camera DIR``), it watches the encoder; once the count has not changed for ``settle_ms`` of
simulated time and differs from the last photo's, it moves the prototype to that winding (a sweep
with friction and hysteresis) and writes, in a background thread so that the serial line stays
responsive, ``DIR/latest.png`` and then ``DIR/photo_NNN.png`` (each an atomic replace: once the numbered photo exists, latest.png is that photo) and appends a line to
``DIR/photos.jsonl`` (photo, winding, direction). ``DIR/truth.json`` holds the hidden truth, for
checking a calibration afterwards; the measurement path never reads it.
"""

from __future__ import annotations

import os
import threading
from pathlib import Path

from cr_design.hardware.pulley import Calibration


class Camera:
    """Photographs a prototype after every settled move.

    Args:
        prototype: the `cr_design.hardware.synthetic_prototype.Prototype`.
        out_dir: folder for the photos.
        points: M, the number of point markers.
        calibration: the emulator's pulley (counts -> commanded winding).
        settle_ms: how long the encoder must stand still, simulated ms.
    """

    def __init__(self, prototype, out_dir: str | os.PathLike, points: int, calibration: Calibration | None = None,
                 settle_ms: int = 150) -> None:
        from cr_design.io import write_json

        self.prototype = prototype
        self.out = Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        self.points = int(points)
        self.calibration = calibration or Calibration()
        self.settle_ms = int(settle_ms)
        self.photos: list[dict] = []
        self.errors: list[str] = []
        self._counts: int | None = None
        self._still_ms = 0
        self._last_photo_counts = 0
        self._busy = threading.Event()
        self._done = threading.Condition()
        write_json(self.out / "truth.json", {"schema_version": 1, "nominal_length_mm": prototype.nominal.length_mm,
                                             **prototype.truth()})

    def observe(self, counts: int, elapsed_ms: int) -> None:
        """Called by the emulator's loop with the encoder count and the simulated ms since the last call."""
        if counts != self._counts:
            self._counts, self._still_ms = counts, 0
            return
        self._still_ms += elapsed_ms
        if self._still_ms >= self.settle_ms and counts != self._last_photo_counts and not self._busy.is_set():
            self._last_photo_counts = counts
            self._busy.set()
            threading.Thread(target=self._shoot, args=(counts,), name="cr-design-camera", daemon=True).start()

    def _shoot(self, counts: int) -> None:
        from cr_design.explog import append_record
        from cr_design.errors import InputError

        try:
            w = self.calibration.counts_to_mm(counts)
            self.prototype.move_to(w)
            photo = self.prototype.photograph(self.points)
            name = f"photo_{len(self.photos) + 1:03d}.png"
            # latest.png first: whoever waits for the new numbered photo then finds latest.png current
            for final in ("latest.png", name):
                tmp = self.out / f".{final}.tmp.png"
                photo.save(tmp)
                os.replace(tmp, self.out / final)
            rec = append_record(self.out / "photos.jsonl", {"type": "photo", "photo": name, "encoder_counts": counts,
                                                           "winding_mm": w, "direction": self.prototype.direction,
                                                           "points": self.points})
            with self._done:
                self.photos.append(rec)
                self._done.notify_all()
        except (InputError, OSError, ValueError) as exc:
            with self._done:
                self.errors.append(f"camera at {counts} counts: {exc}")
                self._done.notify_all()
        finally:
            self._busy.clear()

    def wait(self, count: int, timeout_s: float = 30.0) -> bool:
        """Wait until ``count`` photos exist (True) or the timeout passes or a photo failed (False)."""
        with self._done:
            return self._done.wait_for(lambda: len(self.photos) >= count or bool(self.errors), timeout_s) and \
                len(self.photos) >= count

"""Our optimized designs, computed once per reproduction and shared by the studies.

Several studies need the same optimized design (Table 2 and Figures 7 and 8, for example); the
first one that asks runs the optimizer and writes ``out_dir/results/<key>.json``, the others read
it. The file holds the run's [`OptimizationResult`][cr_design.optimize.OptimizationResult] in its one JSON form
(``report.json`` of ``cr-design optimize``, read back by
[`from_report_dict`][cr_design.optimize.OptimizationResult.from_report_dict]) with the record's key, mode and
wall time. A cached record is used only when it was made with the same settings (quick or full,
seed, targets, R).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cr_design import io
from cr_design.reading import read_json
from cr_design.design import Design
from cr_design.optimize.result import OptimizationResult
from cr_design.studies.presets import Purpose, Settings

#: Version of the record files; 2: the run's report under ``"result"`` (1 copied its fields).
RECORD_SCHEMA = 2
KIND = "cr-design study run"


@dataclass(frozen=True)
class Optimized:
    """Our optimized design for one target (or, for the gait study, several): one GA run."""

    key: str
    """Cache key (``table2_circle``, ``gait``, ``convergence_plain_circle_s1``)."""
    study: str
    """Study name."""
    quick: bool
    """Made by a quick (smoke) run."""
    wall_s: float
    """Wall time of the optimization and its recompute, s."""
    result: OptimizationResult
    """The run (shapes left out when read back from the cache)."""

    @property
    def targets(self) -> tuple[str, ...]:
        """Target spec(s)."""
        return tuple(self.result.problem.targets)

    @property
    def seed(self) -> int:
        """Optimizer seed."""
        return self.result.seed

    @property
    def design(self) -> Design:
        """The optimized design (with poses for several targets)."""
        return self.result.design

    @property
    def E_percent(self) -> float:
        """E (Eq. 6) that the optimizer reports, reduced model, % (over all poses: see ``pose_E_percent``)."""
        return float(self.result.E_percent)

    @property
    def z_mm2(self) -> float:
        """z (Eq. 5), mm^2."""
        return float(self.result.z_mm2)

    @property
    def history(self) -> tuple[float, ...]:
        """Best E per generation, %."""
        return tuple(float(v) for v in self.result.history)

    @property
    def pose_E_percent(self) -> tuple[float, ...]:
        """E per target, % (one value for a single target)."""
        return tuple(float(v) for v in self.result.pose_E_percent)

    @property
    def report(self) -> dict[str, Any]:
        """The optimizer's report (``OptimizationResult.to_report_dict()``)."""
        return self.result.to_report_dict()

    def to_dict(self) -> dict[str, Any]:
        """The record file's JSON object."""
        return {"kind": KIND, "schema_version": RECORD_SCHEMA, "key": self.key, "study": self.study,
                "quick": self.quick, "wall_s": self.wall_s, "result": self.result.to_report_dict()}

    @classmethod
    def from_dict(cls, obj: dict[str, Any]) -> Optimized:
        """Inverse of `to_dict`."""
        if obj.get("kind") != KIND or obj.get("schema_version") != RECORD_SCHEMA:
            raise ValueError("not a study run record of this version")
        return cls(str(obj["key"]), str(obj["study"]), bool(obj["quick"]), float(obj["wall_s"]),
                   OptimizationResult.from_report_dict(obj["result"]))


def _record_path(out_dir: str | Path, key: str) -> Path:
    return Path(out_dir) / "results" / f"{key}.json"


def _load_cached(path: Path, settings: Settings, seed: int, targets: tuple[str, ...],
                 radius_mm: float) -> Optimized | None:
    if not path.is_file():
        return None
    try:
        rec = Optimized.from_dict(read_json(path, "result"))
    except (KeyError, TypeError, ValueError):
        return None
    if (rec.quick != settings.quick or rec.seed != seed or rec.targets != targets
            or rec.result.problem.radius_mm != radius_mm):
        return None
    return rec


def optimized(key: str, targets: str | tuple[str, ...], study: str, settings: Settings, out_dir: str | Path,
              seed: int | None = None, purpose: Purpose = Purpose.TABLE, **overrides: Any) -> Optimized:
    """Our optimized design for ``targets`` in ``study``; computed once, then read from the cache.

    Args:
        key: cache key, the file stem of ``results/<key>.json``.
        targets: one target spec, or several for a multi-shape (gait) design.
        study: the paper's study name, giving N, M, L, the grids and the crossings.
        settings: quick or full, workers.
        out_dir: the reproduction folder.
        seed: optimizer seed (default ``settings.seed``).
        purpose: which budget of `Settings.optimizer_config` applies.
        overrides: passed to [`cr_design.optimize.study_problem`][cr_design.optimize.study_problem] (``monotone=True``, ...).

    Under ``settings.setup`` the targets get its parameters and the problem its R (an explicit
    ``radius_mm`` override wins).

    The cache key of a seed other than ``settings.seed`` is ``<key>_seed<seed>``.
    """
    from cr_design.optimize import optimize, study_problem

    targets = (targets,) if isinstance(targets, str) else tuple(targets)
    if settings.setup is not None:
        targets = tuple(settings.setup.target_spec(t) for t in targets)
        if overrides.get("radius_mm") is None:
            overrides["radius_mm"] = settings.setup.radius_mm
    seed = settings.seed if seed is None else seed
    key = key if seed == settings.seed else f"{key}_seed{seed}"
    path = _record_path(out_dir, key)
    spec: str | list[str] = targets[0] if len(targets) == 1 else list(targets)
    problem = study_problem(study, spec, **overrides)
    cached = _load_cached(path, settings, seed, targets, problem.radius_mm)
    if cached is not None:
        return cached
    t0 = time.perf_counter()
    result = optimize(problem, settings.optimizer_config(purpose), seed=seed, progress=False)
    out = Optimized(key, study, settings.quick, time.perf_counter() - t0, result)
    io.write_json(path, out.to_dict())
    return out


def optimized_runs(key: str, targets: str | tuple[str, ...], study: str, settings: Settings, out_dir: str | Path,
                   seeds: tuple[int, ...] | None = None, purpose: Purpose = Purpose.TABLE,
                   **overrides: Any) -> list[Optimized]:
    """One `optimized` run per seed (default ``settings.seeds``), in seed order."""
    return [optimized(key, targets, study, settings, out_dir, seed=s, purpose=purpose, **overrides)
            for s in (settings.seeds if seeds is None else seeds)]


def best_run(runs: list[Optimized], out_dir: str | Path | None = None, name: str | None = None) -> Optimized:
    """The run with the smallest E (a NaN E counts as worst; ties go to the lower seed).

    With ``out_dir`` and ``name``, its design is written to ``designs/<name>.json`` (a design
    file that ``cr-design simulate`` and ``verify`` read).
    """
    best = min(runs, key=lambda r: (not math.isfinite(r.E_percent), r.E_percent, r.seed))
    if out_dir is not None and name:
        io.save_design(Path(out_dir) / "designs" / f"{name}.json", best.design)
    return best

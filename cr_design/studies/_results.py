"""Inputs and shared results of the studies: the published designs, run settings, our optimized
designs (computed once per run and cached under ``out_dir/results/``) and the error of a design.

Several studies need the same optimized design (Table 2 and Figures 7 and 8, for example); the
first one that asks runs the optimizer and writes ``results/<key>.json``, the others read it. A
cached result is used only when it was made with the same settings (quick or full, seed).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from cr_design import io
from cr_design.design import Design
from cr_design.metrics import target_error
from cr_design.optimize.studies import STUDIES
from cr_design.setups import Setup

#: The paper's three studies (NOTES.md, :data:`cr_design.optimize.STUDIES`): M, the number of
#: representative points, and the largest w of the grid.
STUDY_POINTS = {name: study.points for name, study in STUDIES.items()}
STUDY_W_MAX_MM = {name: study.w_grid.maximum for name, study in STUDIES.items()}
STUDY_LABEL = {"plain": "plain", "penetration-1": "penetration (i)", "penetration-2": "penetration (ii)"}
TABLE_STUDY = {2: "plain", 3: "penetration-1", 4: "penetration-2"}
#: The paper's figure numbers: shapes and bar charts per table.
TABLE_FIGURES = {2: (7, 8), 3: (9, 10), 4: (11, 12)}

RESULTS_SCHEMA = 1


@dataclass(frozen=True)
class Published:
    """One published design of the paper (data/published.json) with its design file."""

    key: str
    """Design name (``table2_circle``), also the file stem in data/designs/."""
    target: str
    """Target spec."""
    study: str
    """Study name (``plain``, ``penetration-1``, ``penetration-2``)."""
    table: int
    """The paper's table number."""
    design: Design
    """The paper's design in this project's convention."""
    sim_bound_E_percent: float | None
    """The paper's bound on E in simulation, %."""
    prototype_bound_E_percent: float | None
    """The paper's bound on E on the prototype, %."""

    @property
    def points(self) -> int:
        """M of the study."""
        return STUDY_POINTS[self.study]

    @property
    def label(self) -> str:
        """A short target label for tables and plots."""
        return self.target.replace("inchworm:", "inchworm ")


@lru_cache(maxsize=8)
def published(setup: Setup | None = None) -> tuple[Published, ...]:
    """The nine published designs in the paper's order (under ``setup``: its R and target parameters,
    each design at the paper's winding in the paper's convention)."""
    obj = io.read_json(io.data_path("published.json"), "published.json")
    out = []
    for rec in obj["designs"]:
        design = io.load_design(io.data_path("designs", f"{rec['design']}.json"))
        target = rec["target"]
        if setup is not None:
            design, target = setup.apply(design), setup.target_spec(target)
        out.append(Published(rec["design"], target, rec["study"], int(rec["table"]), design,
                             rec.get("sim_bound_E_percent"), rec.get("prototype_bound_E_percent")))
    return tuple(out)


def published_for_table(table: int, setup: Setup | None = None) -> tuple[Published, ...]:
    """The published designs of one of the paper's tables (2, 3 or 4), under ``setup`` if given."""
    return tuple(p for p in published(setup) if p.table == table)


@dataclass(frozen=True)
class Settings:
    """How thoroughly a reproduction runs.

    The optimizer budgets below are per optimization run. Quick mode is a smoke run (a few
    generations of a small population); the full run uses the optimizer's defaults (the paper's
    stop rule) with a wall-time cap, so that the whole reproduction stays under 30 minutes on a
    2-core machine.
    """

    quick: bool = False
    """Smoke run: small population, few generations."""
    workers: int | None = None
    """Worker processes for the optimizer's fitness evaluations (None: its default)."""
    seed: int = 0
    """First seed of every optimization; the full run also uses the next two (best of three)."""
    setup: Setup | None = None
    """R and target parameters of every design and target (None: the defaults of NOTES.md)."""

    @property
    def seeds(self) -> tuple[int, ...]:
        """Seeds of each optimization: best of three in the full run, one in a quick run."""
        return (self.seed,) if self.quick else (self.seed, self.seed + 1, self.seed + 2)

    def optimizer_config(self, purpose: str = "table"):
        """An :class:`cr_design.optimize.OptimizerConfig` for ``purpose`` (table, convergence, gait)."""
        from cr_design.optimize import OptimizerConfig

        if self.quick and purpose == "setup":
            # the paper_setup study's rerun of nine targets: a smaller smoke run still
            kw: dict[str, Any] = {"population": 8, "generations": 3, "budget_s": 1.5, "workers": 1, "polish_starts": 0,
                                  "variant": "w-gene"}
        elif self.quick:
            # a smoke run: a small population for a few generations, in this process (no pool start-up)
            kw = {"population": 16, "generations": 12, "budget_s": 5.0, "workers": 1, "polish_starts": 0}
        else:
            kw = {"budget_s": {"table": 75.0, "convergence": 75.0, "gait": 120.0, "setup": 75.0}[purpose]}
        if self.workers is not None:
            kw["workers"] = self.workers
        return OptimizerConfig.from_settings(**kw)

    def to_dict(self) -> dict[str, Any]:
        return {"quick": self.quick, "seed": self.seed,
                "setup": None if self.setup is None else self.setup.to_dict()}


@dataclass(frozen=True)
class Optimized:
    """Our optimized design for one target (or, for the gait study, several)."""

    key: str
    """Cache key (``table2_circle``, ``gait``, ``convergence_plain_circle_s1``)."""
    targets: tuple[str, ...]
    """Target spec(s)."""
    study: str
    """Study name."""
    seed: int
    """Optimizer seed."""
    design: Design
    """The optimized design (with poses for several targets)."""
    E_percent: float
    """E (Eq. 6) that the optimizer reports, reduced model, % (sum over poses: see ``pose_E_percent``)."""
    z_mm2: float
    """z (Eq. 5), mm^2."""
    history: tuple[float, ...]
    """Best E per generation, %."""
    pose_E_percent: tuple[float, ...]
    """E per target, % (one value for a single target)."""
    wall_s: float
    """Wall time of the optimization, s."""
    report: dict[str, Any]
    """The optimizer's full report (``OptimizationResult.to_report_dict()``)."""


def _result_path(out_dir: str | Path, key: str) -> Path:
    return Path(out_dir) / "results" / f"{key}.json"


def _load_cached(path: Path, settings: Settings, seed: int, targets: tuple[str, ...],
                 radius_mm: float) -> Optimized | None:
    if not path.is_file():
        return None
    try:
        obj = io.read_json(path, "result")
        if (obj.get("schema_version") != RESULTS_SCHEMA or obj.get("quick") != settings.quick
                or obj.get("seed") != seed or tuple(obj.get("targets", ())) != targets
                or obj.get("radius_mm", 10.0) != radius_mm):
            return None
        return Optimized(obj["key"], tuple(obj["targets"]), obj["study"], int(obj["seed"]),
                         io.design_from_dict(obj["design"]), float(obj["E_percent"]), float(obj["z_mm2"]),
                         tuple(float(v) for v in obj["history"]), tuple(float(v) for v in obj["pose_E_percent"]),
                         float(obj["wall_s"]), dict(obj.get("report", {})))
    except (KeyError, TypeError, ValueError):
        return None


def optimized(key: str, targets: str | tuple[str, ...], study: str, settings: Settings, out_dir: str | Path,
              seed: int | None = None, purpose: str = "table", **overrides: Any) -> Optimized:
    """Our optimized design for ``targets`` in ``study``; computed once, then read from the cache.

    Args:
        key: cache key, the file stem of ``results/<key>.json``.
        targets: one target spec, or several for a multi-shape (gait) design.
        study: the paper's study name, giving N, M, L, the grids and the crossings.
        settings: quick or full, workers.
        out_dir: the reproduction folder.
        seed: optimizer seed (default ``settings.seed``).
        purpose: which budget of :meth:`Settings.optimizer_config` applies.
        overrides: passed to :func:`cr_design.optimize.study_problem` (``monotone=True``, ...).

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
    path = _result_path(out_dir, key)
    spec: str | list[str] = targets[0] if len(targets) == 1 else list(targets)
    problem = study_problem(study, spec, **overrides)
    cached = _load_cached(path, settings, seed, targets, problem.radius_mm)
    if cached is not None:
        return cached
    t0 = time.perf_counter()
    result = optimize(problem, settings.optimizer_config(purpose), seed=seed, progress=False)
    wall = time.perf_counter() - t0
    report = result.to_report_dict()
    pose_e = tuple(float(p["E_percent"]) for p in report.get("poses", ())) or (float(result.E_percent),)
    out = Optimized(key, targets, study, seed, result.design, float(result.E_percent), float(result.z_mm2),
                    tuple(float(v) for v in result.history), pose_e, wall, report)
    io.write_json(path, {
        "schema_version": RESULTS_SCHEMA, "key": key, "targets": list(targets), "study": study,
        "seed": seed, "quick": settings.quick, "radius_mm": problem.radius_mm, "design": io.design_to_dict(out.design),
        "E_percent": out.E_percent, "z_mm2": out.z_mm2, "history": list(out.history),
        "pose_E_percent": list(pose_e), "wall_s": wall, "report": report,
    })
    return out


def optimized_runs(key: str, targets: str | tuple[str, ...], study: str, settings: Settings, out_dir: str | Path,
                   seeds: tuple[int, ...] | None = None, purpose: str = "table", **overrides: Any) -> list[Optimized]:
    """One :func:`optimized` run per seed (default ``settings.seeds``), in seed order."""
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


@dataclass(frozen=True)
class Evaluation:
    """A design simulated by one model and scored against a target."""

    shape: Any
    """The :class:`cr_design.shape.Shape`, or None when the model raised instead of returning one."""
    E_percent: float
    """E (Eq. 6), %; NaN when the solve failed."""
    z_mm2: float
    """z (Eq. 5), mm^2; NaN when the solve failed."""
    message: str = "ok"
    """The solver's message, or the error that the model raised."""

    @property
    def converged(self) -> bool:
        return self.shape is not None and bool(self.shape.converged)


def score(shape, target_spec: str, points: int) -> tuple[float, float]:
    """(E %, z mm^2) of a shape against a target with M = ``points``; NaN for a failed solve."""
    from cr_design.targets import make_target

    if shape is None or not shape.converged:
        return math.nan, math.nan
    err = target_error(shape, make_target(target_spec, shape.length_mm), points)
    return err.E_percent, err.z_mm2


@lru_cache(maxsize=256)
def evaluate(design: Design, target_spec: str, points: int, model: str = "reduced") -> Evaluation:
    """Simulate ``design`` with ``model`` (``"reduced"`` or ``"exudyn"``) and score it.

    Memoized: the studies of one run share the (frozen) designs, so each shape is solved once. A
    model that raises (rather than returning a failed Shape) gives an Evaluation without a shape
    whose message names the error, so that one bad solve does not end a whole study.
    """
    from cr_design.models import simulate

    try:
        shape = simulate(design, model=model)
    except Exception as exc:  # noqa: BLE001 - recorded and shown in the report
        return Evaluation(None, math.nan, math.nan, f"{model} model raised {type(exc).__name__}: {exc}")
    e, z = score(shape, target_spec, points)
    return Evaluation(shape, e, z, shape.message)

"""Checkpoints: the whole state of a run after each generation, as JSON (never pickle).

``DIR/checkpoint.json`` holds the problem, the config, the seed, the GA state (population,
fitness, RNG state), the fitness cache (so that resumed runs count evaluations and solves as an
uninterrupted run does), the history and the elapsed time. It is written atomically, so a run
killed at any point leaves the last completed generation on disk; resuming repeats the
interrupted generation with the same random numbers and ends with the same result.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from cr_design.errors import InputError
from cr_design.optimize.fitness import Evaluation
from cr_design.optimize.ga import Genome

FILENAME = "checkpoint.json"
KIND = "cr-design optimize checkpoint"
SCHEMA_VERSION = 1


@dataclass
class RunState:
    """The mutable bookkeeping of a run besides the GA itself."""

    cache: dict[Genome, Evaluation] = field(default_factory=dict)
    """Fitness of every distinct genome evaluated so far."""
    history: list[float] = field(default_factory=list)
    """Best E (percent) after each generation."""
    history_s: list[float] = field(default_factory=list)
    """Elapsed wall time at the end of each generation, s."""
    evaluations: int = 0
    """Distinct genomes evaluated."""
    solves: int = 0
    """Equilibrium solves."""
    failed_solves: int = 0
    """Solves that did not converge."""
    elapsed_s: float = 0.0
    """Wall time of the completed generations, s."""

    def to_dict(self) -> dict:
        return {
            "cache": [[list(g), e.z_mm2, list(e.pose_z_mm2), list(e.w_index), e.solves, e.failed_solves]
                      for g, e in self.cache.items()],
            "history": list(self.history),
            "history_s": list(self.history_s),
            "evaluations": self.evaluations,
            "solves": self.solves,
            "failed_solves": self.failed_solves,
            "elapsed_s": self.elapsed_s,
        }

    @classmethod
    def from_dict(cls, obj: dict) -> RunState:
        cache = {tuple(int(v) for v in g): Evaluation(float(z), tuple(float(v) for v in pz), tuple(int(v) for v in wi),
                                                      int(s), int(f))
                 for g, z, pz, wi, s, f in obj["cache"]}
        return cls(cache, [float(v) for v in obj["history"]], [float(v) for v in obj["history_s"]],
                   int(obj["evaluations"]), int(obj["solves"]), int(obj["failed_solves"]), float(obj["elapsed_s"]))


def checkpoint_path(folder: str | Path) -> Path:
    """The checkpoint file of a run folder."""
    return Path(folder) / FILENAME


def save_checkpoint(folder: str | Path, problem: dict, config: dict, seed: int, ga_state: dict,
                    state: RunState, finished: bool = False) -> None:
    """Write the checkpoint atomically."""
    from cr_design.io import write_json

    write_json(checkpoint_path(folder), {
        "kind": KIND,
        "schema_version": SCHEMA_VERSION,
        "problem": problem,
        "config": config,
        "seed": seed,
        "finished": finished,
        "ga": ga_state,
        "state": state.to_dict(),
    })


def load_checkpoint(folder: str | Path, option: str = "--resume") -> dict:
    """Read and check a run folder's checkpoint.

    Raises:
        InputError: the folder is not a run (no readable checkpoint of this kind).
    """
    from cr_design.reading import read_json

    p = checkpoint_path(folder)
    if not Path(folder).is_dir():
        raise InputError(f"{option}: {str(folder)!r} is not a folder")
    if not p.exists():
        raise InputError(f"{option}: {str(folder)!r} is not an optimization run (no {FILENAME})")
    try:
        obj = read_json(p, option, max_bytes=256 * 2**20)
    except InputError as exc:
        raise InputError(f"{exc} (cannot read the checkpoint)") from None
    if not isinstance(obj, dict) or obj.get("kind") != KIND:
        raise InputError(f"{option}: {str(p)!r} is not a cr-design optimize checkpoint")
    if obj.get("schema_version") != SCHEMA_VERSION:
        raise InputError(f"{option}: checkpoint schema_version {obj.get('schema_version')!r}, expected {SCHEMA_VERSION}")
    for key in ("problem", "config", "seed", "ga", "state"):
        if key not in obj:
            raise InputError(f"{option}: {str(p)!r} lacks {key!r}")
    return obj


def load_run(folder: str | Path, option: str = "--resume"):
    """The (problem, config, seed) of a run folder, to resume it."""
    from cr_design.optimize.config import OptimizerConfig
    from cr_design.optimize.problem import problem_from_dict

    obj = load_checkpoint(folder, option)
    try:
        return problem_from_dict(obj["problem"]), OptimizerConfig.from_dict(obj["config"]), int(obj["seed"])
    except InputError as exc:
        raise InputError(f"{option}: {exc}") from None

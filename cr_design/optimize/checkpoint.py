"""Checkpoints: the whole state of a run after each generation, as JSON (never pickle).

``DIR/checkpoint.json`` holds the problem, the config, the seed, the GA state (population,
fitness, RNG state), the fitness cache (so that resumed runs count evaluations and solves as an
uninterrupted run does), the history and the elapsed time. It is written atomically, so a run
killed at any point leaves the last completed generation on disk; resuming repeats the
interrupted generation with the same random numbers and ends with the same result.
"""

from __future__ import annotations

import json
from pathlib import Path

from cr_design.errors import InputError
from cr_design.optimize.config import OptimizerConfig
from cr_design.optimize.state import Resume, RunState, cache_entry
from cr_design.optimize.problem import Problem

__all__ = ["FILENAME", "KIND", "SCHEMA_VERSION", "CacheText", "RunState", "checkpoint_path", "load_checkpoint", "load_run",
           "resume_point", "save_checkpoint"]

FILENAME = "checkpoint.json"
KIND = "cr-design optimize checkpoint"
SCHEMA_VERSION = 2
"""2: the config holds one object per stage (``ga``, ``termination``, ``fitness``, ``polish``); 1 was flat."""


def checkpoint_path(folder: str | Path) -> Path:
    """The checkpoint file of a run folder."""
    return Path(folder) / FILENAME


class CacheText:
    """The JSON text of a run's fitness cache, one entry per line, each entry encoded once.

    A checkpoint after every generation then encodes only the generation's new genomes, not the
    whole cache again: with the 2,047 genomes of a run on defaults, encoding the whole state took
    70-90 ms per generation, several seconds of a 15 s run. An entry whose evaluation was replaced
    (another object) is encoded afresh.
    """

    def __init__(self) -> None:
        self._lines: dict[tuple, tuple[object, str]] = {}

    def __call__(self, cache: dict) -> str:
        from cr_design.io import dumps

        lines = []
        for g, ev in cache.items():
            hit = self._lines.get(g)
            if hit is None or hit[0] is not ev:
                hit = self._lines[g] = (ev, dumps(cache_entry(g, ev), indent=None).strip())
            lines.append(hit[1])
        return "[\n" + ",\n".join(lines) + "\n]" if lines else "[]"


_CACHE = "cr-design: the fitness cache"


def save_checkpoint(folder: str | Path, problem: dict, config: dict, seed: int, ga_state: dict,
                    state: RunState, finished: bool = False, cache_text: CacheText | None = None) -> None:
    """Write the checkpoint atomically (``cache_text``: the encoder that a run's checkpoints share)."""
    from cr_design.io import dumps, write_text_atomic

    text = dumps({
        "kind": KIND,
        "schema_version": SCHEMA_VERSION,
        "problem": problem,
        "config": config,
        "seed": seed,
        "finished": finished,
        "ga": ga_state,
        "state": {**state.to_dict(cache=False), "cache": _CACHE},
    })
    # the cache is the text's last string: everything after it is numbers and brackets
    head, _, tail = text.rpartition(json.dumps(_CACHE))
    # rewritten every generation: not flushed to disk each time (a killed run still leaves it whole)
    write_text_atomic(checkpoint_path(folder), head + (cache_text or CacheText())(state.cache) + tail,
                      fsync=finished)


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


def resume_point(folder: str | Path, problem: Problem, config: OptimizerConfig, seed: int) -> Resume:
    """Where the run in ``folder`` goes on from; it must be of ``problem``, ``config`` (resolved) and ``seed``.

    The budgets (``generations``, ``evaluations``, ``budget_s``) and ``workers`` may differ (a
    resumed run may run longer); the other settings shape the search and must match.

    Raises:
        InputError: no checkpoint there, or one of another problem, seed or GA settings.
    """
    ck = load_checkpoint(folder)
    if ck["problem"] != _roundtrip(problem.to_dict()) or ck["seed"] != seed:
        raise InputError(f"--resume: the checkpoint in {str(folder)!r} is of another problem or seed")
    if _search(ck["config"]) != _search(_roundtrip(config.to_dict())):
        raise InputError(f"--resume: the checkpoint in {str(folder)!r} was run with other GA settings")
    return Resume(ck["ga"], RunState.from_dict(ck["state"]))


def _search(config: dict) -> dict:
    """The settings of a config's JSON form that shape the search (the budgets and workers aside)."""
    out = {k: v for k, v in config.items() if k != "workers"}
    if isinstance(out.get("termination"), dict):
        out["termination"] = {k: v for k, v in out["termination"].items()
                              if k not in ("generations", "evaluations", "budget_s")}
    return out


def _roundtrip(obj: dict) -> dict:
    """``obj`` as it reads back from JSON (tuples become lists)."""
    from cr_design.io import dumps

    return json.loads(dumps(obj))


def load_run(folder: str | Path, option: str = "--resume") -> tuple[Problem, OptimizerConfig, int]:
    """The (problem, config, seed) of a run folder, to resume it."""
    from cr_design.optimize.problem import problem_from_dict

    obj = load_checkpoint(folder, option)
    try:
        return problem_from_dict(obj["problem"]), OptimizerConfig.from_dict(obj["config"]), int(obj["seed"])
    except InputError as exc:
        raise InputError(f"{option}: {exc}") from None

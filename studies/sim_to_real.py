"""Sim-to-real (beyond the paper): the certified frictionless optima on a synthetic prototype with hidden
friction and structural differences, calibration of mu from five photos, friction-aware and robust
designs and their measured E.

Usage: `python studies/sim_to_real.py OUT_DIR [--quick] [--workers K] [--no-structural]` (the logic lives
in `cr_design.studies.sim_to_real`; ``--no-structural`` switches the truth's structural differences off).
"""

from __future__ import annotations

import sys

from cr_design.studies import StudyOutput, run_study, script_main


def main(out_dir: str, quick: bool = False, workers: int | None = None, structural: bool = True) -> StudyOutput:
    """Run the study with its fixed seed; writes only under ``out_dir``."""
    if structural:
        return run_study("sim_to_real", out_dir, quick=quick, workers=workers)
    from cr_design.studies.sim_to_real import run

    return run(out_dir, quick=quick, workers=workers, structural=False)


def _cli(argv: list[str]) -> int:
    """``--no-structural`` runs the study without the structural differences; everything else is
    the studies' common command line."""
    if "--no-structural" not in argv:
        return script_main("sim_to_real", argv)
    import argparse

    from cr_design.errors import InputError

    ap = argparse.ArgumentParser(prog="studies/sim_to_real.py")
    ap.add_argument("out_dir", metavar="OUT_DIR")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--workers", type=int, default=None, metavar="K")
    ap.add_argument("--no-structural", action="store_true")
    args = ap.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        ap.error(f"--workers must be >= 1, got {args.workers}")
    try:
        out = main(args.out_dir, quick=args.quick, workers=args.workers, structural=False)
    except InputError as exc:
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        return 2
    print(f"sim_to_real: {len(out.tables)} tables, {len(out.figures)} figures in {out.wall_s:.1f} s -> {args.out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(_cli(sys.argv[1:]))

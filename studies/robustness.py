"""Robustness: the nominal, friction-aware and robust design of every target on the same robots as built.

Usage: `python studies/robustness.py OUT_DIR [--quick] [--workers K]` (the logic lives in :mod:`cr_design.studies.robustness`).
"""

from __future__ import annotations

import sys

from cr_design.studies import StudyOutput, run_study, script_main


def main(out_dir: str, quick: bool = False, workers: int | None = None) -> StudyOutput:
    """Run the study with its fixed seed; writes only under ``out_dir``."""
    return run_study("robustness", out_dir, quick=quick, workers=workers)


if __name__ == "__main__":
    sys.exit(script_main("robustness"))

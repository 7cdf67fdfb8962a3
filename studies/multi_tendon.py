"""multi_tendon: one body for circle, two half circles and sine with 1, 2 and 3 motors.

Usage: `python studies/multi_tendon.py OUT_DIR [--quick] [--workers K]` (the logic lives in :mod:`cr_design.studies`).
"""

from __future__ import annotations

import sys

from cr_design.studies import StudyOutput, run_study, script_main


def main(out_dir: str, quick: bool = False, workers: int | None = None) -> StudyOutput:
    """Run the study with its fixed seed; writes only under ``out_dir``."""
    return run_study("multi_tendon", out_dir, quick=quick, workers=workers)


if __name__ == "__main__":
    sys.exit(script_main("multi_tendon"))

"""Table 4 (penetration (ii) study): the three inchworm poses.

Usage: `python studies/table4.py OUT_DIR [--quick] [--workers K]` (the logic lives in `cr_design.studies`).
"""

from __future__ import annotations

import sys

from cr_design.studies import StudyOutput, run_study, script_main


def main(out_dir: str, quick: bool = False, workers: int | None = None) -> StudyOutput:
    """Run the study with its fixed seed; writes only under ``out_dir``."""
    return run_study("table4", out_dir, quick=quick, workers=workers)


if __name__ == "__main__":
    sys.exit(script_main("table4"))

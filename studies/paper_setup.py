"""The paper's unstated setup (R, target constants) inferred from its nine published designs.

Usage: `python studies/paper_setup.py OUT_DIR [--quick] [--workers K] [--setup FILE]` (the logic lives in `cr_design.studies`).
"""

from __future__ import annotations

import sys

from cr_design.studies import StudyOutput, run_study, script_main


def main(out_dir: str, quick: bool = False, workers: int | None = None) -> StudyOutput:
    """Run the study with its fixed seed; writes only under ``out_dir``."""
    return run_study("paper_setup", out_dir, quick=quick, workers=workers)


if __name__ == "__main__":
    sys.exit(script_main("paper_setup"))

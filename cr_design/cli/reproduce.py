"""``cr-design reproduce``: regenerate the paper's tables and figures into a report."""

from __future__ import annotations

from cr_design.cli._common import announce_first_compile, positive_int


def register(sub) -> None:
    from cr_design.studies import ON_REQUEST, STUDY_NAMES

    p = sub.add_parser(
        "reproduce", help="regenerate the paper's tables and figures (report.md, report.html)",
        description="Run every study (Tables 2-4, Figures 7-12, model agreement, convergence, timing, gait) "
                    "and write DIR/report.md and DIR/report.html with the tables and figures (PNG and PDF).")
    p.add_argument("--quick", action="store_true", help="smoke run: few generations, small populations (minutes)")
    p.add_argument("--out", default="reproduce-out", metavar="DIR", help="output folder (default reproduce-out)")
    p.add_argument("--workers", type=positive_int("--workers"), metavar="K",
                   help="optimizer worker processes (default: the optimizer's); --quick with 2 or more "
                        "(default: all CPUs) runs two studies in a second process")
    p.add_argument("--force", action="store_true", help="overwrite a previous reproduction in DIR")
    p.add_argument("--only", metavar="STUDY[,STUDY]",
                   help=f"run only these studies (comma-separated): {', '.join(STUDY_NAMES)}; "
                        f"by default all but {', '.join(ON_REQUEST)}")
    p.add_argument("--setup", metavar="FILE",
                   help="setup file with R and target parameters, e.g. data/setups/paper_inferred.json "
                        "(default: the defaults of NOTES.md)")
    p.set_defaults(func=run)


def run(args) -> int:
    from cr_design.reproduce import format_summary, reproduce

    from cr_design.errors import InputError

    only = None
    if args.only is not None:
        only = tuple(s.strip() for s in args.only.split(",") if s.strip())
        if not only:
            raise InputError("--only: expected one or more study names separated by commas")
    from cr_design.io import load_setup

    setup = load_setup(args.setup) if args.setup else None
    announce_first_compile()
    result = reproduce(args.out, quick=args.quick, workers=args.workers, force=args.force, studies=only, setup=setup)
    print(format_summary(result))
    return 1 if result.failed or result.failed_solves else 0

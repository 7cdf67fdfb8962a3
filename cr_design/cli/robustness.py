"""``cr-design robustness DESIGN --target T``: E on robots as built, its spread and what it is sensitive to."""

from __future__ import annotations

import sys

from cr_design.cli._common import non_negative_int, output_path, positive_float, positive_int
from cr_design.errors import InputError

#: The tolerances used when none are given (neither ``--uncertainty`` nor ``--tolerance``): a
#: printed robot: d_n +-0.3 mm, R +-0.2 mm, E +-10 %.
DEFAULT_TOLERANCES = "d=0.3,R=0.2,E=0.1"


def add_uncertainty_arguments(p, samples: bool = True) -> None:
    """``--uncertainty``, ``--friction-range``, ``--tolerance``, ``--seed`` and (``samples``)
    ``--samples`` (every command that takes uncertainty: ``robustness``, ``build``)."""
    p.add_argument("--uncertainty", metavar="FILE",
                   help="uncertainty file (JSON, docs/how-to/robustness.md); the flags below override its values")
    p.add_argument("--friction-range", metavar="LO:HI",
                   help="the friction coefficient mu, uniform on LO..HI (default: the design's mu, or a "
                        "--calibration file's 95 %% interval)")
    p.add_argument("--tolerance", metavar="KEY=VALUE,...",
                   help="uniform +- tolerances: d=MM (each d_n), R=MM, E=FRACTION, t=MM (disc thickness), "
                        "mass=FRACTION (disc mass), offset=MM and scale=FRACTION (the winding: offset + scale * w); "
                        f"keys not given are 0 (default without --uncertainty: {DEFAULT_TOLERANCES})")
    if samples:
        p.add_argument("--samples", type=positive_int("--samples"), default=256, metavar="N",
                       help="robots as built (>= 2; default 256)")
    p.add_argument("--seed", type=non_negative_int("--seed"), default=0, metavar="S",
                   help="seed of the scenarios (default 0)")


def register(sub) -> None:
    p = sub.add_parser(
        "robustness", help="E of a design on robots as built: median, P95, CVaR, sensitivities",
        description="Draw N robots as built from the uncertainty (scrambled Sobol points, seeded), solve each at the "
                    "commanded winding (or, with --retune, at its own best winding), and report E's median, P90, P95, "
                    "CVaR95 and worst, the share past the reach or failed, and the Sobol indices of E for each "
                    "uncertain parameter (on a separate, smaller sample).")
    p.add_argument("design", help="design file (JSON)")
    p.add_argument("--target", required=True, metavar="SPEC", help="target spec (cr-design targets)")
    add_uncertainty_arguments(p)
    p.add_argument("--calibration", metavar="FILE",
                   help="model calibration file (cr-design calibrate): applied to the design; its mu's 95 %% interval "
                        "is the friction range unless --friction-range or the uncertainty file gives one")
    p.add_argument("--retune", nargs="?", const=10.0, type=positive_float("--retune"), metavar="SPAN_MM",
                   help="re-wind each robot to its best winding within +-SPAN of the design's (default 10 mm, 0.5 mm steps)")
    p.add_argument("--sampling", default="sobol", metavar="METHOD", help="sobol (default) or lhs (Latin hypercube)")
    p.add_argument("--sensitivity-samples", type=non_negative_int("--sensitivity-samples"), metavar="N",
                   help="base points n_s of the Sobol indices' sample (a power of 2; n_s (G + 2) robots for G "
                        "parameters; 0: none; default the largest power of 2 <= N / 4)")
    p.add_argument("--per-segment", action="store_true", help="an index for each d_n (default: one for all d_n)")
    p.add_argument("--points", type=positive_int("--points"), default=6, metavar="M",
                   help="representative points M of E (default 6)")
    p.add_argument("--model", default="reduced", help="reduced (default)")
    p.add_argument("--resolution", type=positive_float("--resolution"), metavar="MM",
                   help="station spacing of the model, mm (default: the model's)")
    p.add_argument("--gravity", action="store_true", help="include the weight of the rod and the discs (-y)")
    p.add_argument("--json", metavar="PATH", help="write every number and the scenario settings as JSON ('-' = stdout)")
    p.add_argument("--plot", metavar="PNG", help="histogram of E and tornado chart of the indices")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def uncertainty_from_args(args, design=None):
    """The [`Uncertainty`][cr_design.robustness.uncertainty.Uncertainty] of ``--uncertainty``,
    ``--friction-range``, ``--tolerance`` (and ``--calibration``'s mu interval, if ``args`` has one)."""
    from dataclasses import replace

    from cr_design.robustness.uncertainty import FrictionRange, Tolerances, Uncertainty

    unc = Uncertainty.load(args.uncertainty) if args.uncertainty else None
    if unc is None:
        unc = Uncertainty(None, Tolerances.parse(DEFAULT_TOLERANCES) if args.tolerance is None else Tolerances())
    if args.tolerance is not None:
        unc = replace(unc, tolerances=Tolerances.parse(args.tolerance, unc.tolerances))
    if args.friction_range is not None:
        unc = replace(unc, friction=FrictionRange.parse(args.friction_range))
    elif unc.friction is None and isinstance(getattr(args, "calibration", None), str):
        unc = replace(unc, friction=FrictionRange.from_calibration(args.calibration))
    return unc


def run(args) -> int:
    from cr_design.cli._common import apply_model_calibration
    from cr_design.io import load_design, write_json
    from cr_design.models import get_model
    from cr_design.progress import Progress
    from cr_design.robustness.report import table
    from cr_design.robustness.run import check_settings, planned_robots, robustness
    from cr_design.robustness.scenarios import METHODS, nominal
    from cr_design.targets import make_target
    from cr_design.validate import choice

    if args.samples < 2:
        raise InputError(f"--samples: must be >= 2, got {args.samples}")
    choice("--sampling", args.sampling, METHODS)
    choice("--model", args.model, ("reduced",))
    if args.json and args.json != "-":
        output_path("--json", args.json)
    if args.plot:
        output_path("--plot", args.plot)
    design = apply_model_calibration(load_design(args.design), args.calibration)
    if design.poses:
        raise InputError("DESIGN: a multi-pose design; give one pose's design (cr-design simulate --pose K)")
    target = make_target(args.target, design.length_mm)
    unc = uncertainty_from_args(args, design)
    try:
        check_settings(args.samples, args.sensitivity_samples, args.retune, 0.5)
    except InputError as exc:
        raise InputError(f"--{str(exc).replace('sensitivity samples', 'sensitivity-samples')}") from None
    kwargs = {"gravity": True} if args.gravity else {}
    if args.resolution is not None:
        kwargs["resolution_mm"] = args.resolution
    model = get_model(args.model, **kwargs)
    total = planned_robots(nominal(design, unc), unc, args.samples, args.sensitivity_samples, args.per_segment)
    with Progress(total, "robustness", enabled=not args.no_progress) as bar:
        report = robustness(design, target, unc, args.samples, args.retune, args.seed, points=args.points,
                            model=model, method=args.sampling, sensitivity_samples=args.sensitivity_samples,
                            per_segment=args.per_segment, on_robot=bar.update, target_spec=args.target)
    if args.json:
        write_json(args.json, report.to_dict())
    if args.plot:
        from cr_design.cli._common import save_figure
        from cr_design.plotting.robustness import plot_robustness

        save_figure(plot_robustness(report, title=args.design), args.plot)
    if args.json != "-":
        print(table(report), file=sys.stdout)
    return 0

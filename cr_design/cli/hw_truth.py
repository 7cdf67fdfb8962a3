"""Truth mode of ``cr-design hw emulate``: ``--prototype DESIGN --camera DIR`` makes the emulator drive
and photograph a synthetic prototype (`cr_design.hardware.synthetic_prototype`,
`cr_design.hardware.camera`)."""

from __future__ import annotations

from cr_design.cli._common import finite_float, positive_int
from cr_design.errors import InputError


def add_arguments(q) -> None:
    """Add the truth-mode options to the ``hw emulate`` parser."""
    q.add_argument("--prototype", metavar="DESIGN",
                   help="truth mode: drive a synthetic prototype of this design (hidden friction, rigid discs, build "
                        "tolerances) and photograph it after every settled move into --camera DIR")
    q.add_argument("--camera", metavar="DIR", help="truth mode: folder for the photos (latest.png, photo_NNN.png)")
    q.add_argument("--truth-seed", type=int, default=0, metavar="S", help="truth mode: seed of the hidden build (default 0)")
    q.add_argument("--mu-true", type=finite_float("--mu-true"), metavar="MU",
                   help="truth mode: the prototype's friction coefficient (default: drawn from 0.1..0.3 by the seed)")
    q.add_argument("--points", type=positive_int("--points"), default=6, metavar="M",
                   help="truth mode: point markers on the rod (default 6)")
    q.add_argument("--calibration", metavar="FILE", help="truth mode: pulley calibration of the emulated motor")


def camera(args):
    """The truth-mode camera of ``hw emulate`` (None without --prototype)."""
    if args.prototype is None:
        if args.camera is not None or args.mu_true is not None:
            raise InputError("--camera/--mu-true: only with --prototype DESIGN (truth mode)")
        return None
    if args.camera is None:
        raise InputError("--camera: required with --prototype (the folder for the photos)")
    from cr_design.cli._common import output_path
    from cr_design.hardware.camera import Camera
    from cr_design.hardware.pulley import load_pulley
    from cr_design.io import load_design
    from cr_design.hardware.synthetic_prototype import Prototype, TruthSettings

    if args.truth_seed < 0:
        raise InputError(f"--truth-seed: must be >= 0, got {args.truth_seed}")
    if args.mu_true is not None and not 0 <= args.mu_true <= 1:
        raise InputError(f"--mu-true: must be in 0..1, got {args.mu_true:g}")
    from pathlib import Path

    if Path(args.camera).exists() and not Path(args.camera).is_dir():
        raise InputError(f"--camera: {args.camera!r} is a file; expected a folder for the photos")
    out = output_path("--camera", str(Path(args.camera) / "truth.json"))
    proto = Prototype(load_design(args.prototype), TruthSettings(friction_coefficient=args.mu_true, seed=args.truth_seed))
    return Camera(proto, out.parent, args.points, load_pulley(args.calibration))

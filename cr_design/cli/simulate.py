"""``cr-design simulate DESIGN.json``: the equilibrium shape of a design (one winding or a sweep)."""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace

import numpy as np

from cr_design.cli._common import (add_calibration_argument, finite_float, load_run_design, positive_float,
                                   positive_int)
from cr_design.errors import InputError


#: Most windings of one sweep (the reduced model; the Exudyn model, about 10 times slower a winding,
#: takes at most MAX_SWEEP_WINDINGS_EXUDYN).
MAX_SWEEP_WINDINGS = 1000
MAX_SWEEP_WINDINGS_EXUDYN = 100


def parse_sweep(text: str) -> tuple[float, float, float]:
    """An argparse type: ``START:STOP:STEP`` in mm (three finite numbers, STEP > 0)."""
    parts = text.split(":")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"--sweep must be START:STOP:STEP in mm, got {text!r}")
    try:
        start, stop, step = (float(v) for v in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--sweep must be three numbers START:STOP:STEP, got {text!r}") from None
    if not all(math.isfinite(v) for v in (start, stop, step)):
        raise argparse.ArgumentTypeError(f"--sweep values must be finite, got {text!r}")
    if step <= 0:
        raise argparse.ArgumentTypeError(f"--sweep STEP must be > 0, got {step:g}")
    n = abs(stop - start) / step + 1
    if n > MAX_SWEEP_WINDINGS:
        raise argparse.ArgumentTypeError(f"--sweep takes at most {MAX_SWEEP_WINDINGS} windings, got {math.floor(n):d}"
                                         f" ({text!r}); use a larger STEP")
    return start, stop, step


def parse_sweeps(text: str) -> tuple[tuple[float, float, float], ...]:
    """An argparse type: one or more runs ``START:STOP:STEP`` joined by commas, mm.

    ``0:60:2,60:0:-2`` winds from 0 to 60 mm and releases back to 0 (a hysteresis loop with
    friction). STEP may carry the run's sign (``60:0:-2``) or not (``60:0:2``); its size must be > 0.
    """
    runs = []
    for part in text.split(","):
        bits = part.strip().split(":")
        negative = len(bits) == 3 and bits[2].strip().startswith("-")
        if negative:
            bits[2] = bits[2].strip()[1:]
        start, stop, step = parse_sweep(":".join(bits))
        if negative and stop > start:
            raise argparse.ArgumentTypeError(f"--sweep: a negative STEP needs STOP < START, got {part!r}")
        runs.append((start, stop, step))
    total = sum(math.floor(abs(b - a) / st + 1e-9) + 1 for a, b, st in runs)
    if total > MAX_SWEEP_WINDINGS:
        raise argparse.ArgumentTypeError(f"--sweep takes at most {MAX_SWEEP_WINDINGS} windings, got {total}")
    return tuple(runs)


def sweeps_values(runs: tuple[tuple[float, float, float], ...]) -> np.ndarray:
    """The windings of consecutive runs (a run's first value is dropped where it repeats the last), mm."""
    out: list[float] = []
    for run in runs:
        ws = list(sweep_values(*run))
        if out and abs(ws[0] - out[-1]) < 1e-12:
            ws = ws[1:]
        out.extend(ws)
    return np.asarray(out, dtype=float)


def sweep_values(start: float, stop: float, step: float) -> np.ndarray:
    """Windings from START to STOP inclusive (STOP < START runs downwards), mm."""
    n = int(math.floor(abs(stop - start) / step + 1e-9))
    sign = 1.0 if stop >= start else -1.0
    ws = start + sign * step * np.arange(n + 1)
    if abs(ws[-1] - stop) > 1e-9 * max(1.0, abs(stop)):
        ws = np.append(ws, stop)
    else:
        ws[-1] = stop
    return ws


def register(sub) -> None:
    p = sub.add_parser(
        "simulate", help="equilibrium shape of a design at a winding (or a sweep of windings)",
        description="Solve the static equilibrium of DESIGN.json with the reduced model (CasADi/IPOPT) or "
                    "the Exudyn model; print a summary, write the shape as JSON, plot it.")
    p.add_argument("design", help="design file (JSON)")
    p.add_argument("--model", default="reduced", help="reduced (default) or exudyn")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--winding", type=finite_float("--winding"), metavar="MM",
                   help="winding w in mm (default: the design's)")
    g.add_argument("--sweep", type=parse_sweeps, metavar="START:STOP:STEP[,...]",
                   help="windings from START to STOP (both included) in steps of STEP, mm; runs joined by "
                        "commas follow each other (0:60:2,60:0:-2 winds up and releases: with friction a "
                        "hysteresis loop, each step's direction from the change of the winding)")
    p.add_argument("--direction", default="wind", metavar="DIR",
                   help="with friction (the design's tendon.friction_coefficient): the slip branch, wind "
                        "(default; the tendon slides toward the motor) or release; for --sweep the "
                        "direction of the first step")
    g.add_argument("--pose", type=positive_int("--pose"), metavar="K", help="use the winding of pose K (1-based)")
    p.add_argument("--resolution", type=positive_float("--resolution"), metavar="MM",
                   help="station spacing of the model, mm (default: the model's)")
    p.add_argument("--start", metavar="FROM",
                   help="with --model exudyn: reduced (warm start from the reduced shape, default) or straight "
                        "(load steps from the straight rod, nothing taken from the reduced model)")
    p.add_argument("--gravity", action="store_true", help="include the weight of the rod and the discs (-y)")
    p.add_argument("--target", metavar="SPEC",
                   help="score the shape(s) against this target (E of Eq. 6, z of Eq. 5); with --pose the "
                        "pose's target is the default")
    p.add_argument("--points", type=positive_int("--points"), default=6, metavar="M",
                   help="representative points M for --target (default 6; the studies use 6, 9 or 6)")
    p.add_argument("--setup", metavar="FILE",
                   help="setup file (e.g. data/setups/paper_inferred.json): its R replaces the design's, the "
                        "design's winding keeps its paper-convention value w L / l0, and the target gets the "
                        "setup's parameters")
    p.add_argument("--json", metavar="PATH", help="write the shape(s) as JSON ('-' = stdout)")
    p.add_argument("--plot", metavar="PNG", help="plot rod, discs, tendon and tension (and the target)")
    add_calibration_argument(p)
    p.set_defaults(func=run)



def run(args) -> int:
    from cr_design.io import shape_to_dict
    from cr_design.models import get_model

    from cr_design.design import check_direction

    direction = check_direction(args.direction, "--direction")
    setup = None
    if args.setup:
        from cr_design.io import load_setup

        setup = load_setup(args.setup)
    design = load_run_design(args)
    spec = args.target
    if spec is None and args.pose is not None:
        spec = design.poses[args.pose - 1].target
    if setup is not None:
        # the design's own winding keeps the paper's convention; an explicit --winding is a tendon length
        design = setup.apply(design) if args.winding is None else setup.apply(design).with_winding(args.winding)
        spec = setup.target_spec(spec) if spec is not None else None
    if spec is not None:
        from cr_design.targets import make_target

        target = make_target(spec, design.length_mm)  # a bad spec fails here, before any solve
    kwargs = {}
    if args.resolution is not None:
        kwargs["resolution_mm"] = args.resolution
    if args.gravity:
        kwargs["gravity"] = True
    if args.start is not None:
        kwargs["start"] = _start(args)
    model = get_model(args.model, **kwargs)
    if args.sweep is not None:
        ws = sweeps_values(args.sweep)
        if args.model == "exudyn" and len(ws) > MAX_SWEEP_WINDINGS_EXUDYN:
            raise InputError(f"--sweep: at most {MAX_SWEEP_WINDINGS_EXUDYN} windings with --model exudyn, got {len(ws)}")
        for w in (ws.min(), ws.max()):
            design.check_winding(float(w), field_name="--sweep")
        shapes = _sweep(model, design, ws, direction)
    else:
        shapes = [_solve(model, design, direction)]
    errors = None
    if spec is not None:
        from cr_design.metrics import target_error

        errors = [target_error(s, target, args.points) for s in shapes]
        scores = [None if e is None else {"E_percent": e.E_percent, "z_mm2": e.z_mm2} for e in errors]
    if args.json:
        doc = {"shapes": [shape_to_dict(s) for s in shapes]} if args.sweep is not None else shape_to_dict(shapes[0])
        if spec is not None:
            doc = dict(doc, target=spec, points=args.points,
                       **({"errors": scores} if args.sweep is not None else (scores[0] or {})))
        _write_doc(args.json, doc)
    if args.plot:
        from cr_design.cli._common import save_figure
        from cr_design.plotting.simulate import plot_simulation

        if _reverses(shapes):
            from cr_design.plotting.hysteresis import plot_hysteresis

            from pathlib import Path

            fig = plot_hysteresis(shapes, title=Path(args.design).name)
        else:
            fig = plot_simulation(shapes, title=f"{args.design}")
        if spec is not None and not _reverses(shapes):
            from cr_design.plotting.shapes import draw_target

            draw_target(fig.axes[0], target, points=args.points, label=f"target {spec}")
            fig.axes[0].legend(loc="best", fontsize=7)
        save_figure(fig, args.plot)
    if args.json != "-":
        _summary(shapes, sys.stdout, errors)
    return 0 if all(s.converged for s in shapes) else 1


def _write_doc(path: str, doc: dict) -> None:
    """Write the JSON document; a sweep's shapes one to a line (the same JSON as the indented form,
    written about twice as fast: the encoder of indented JSON is Python's, the compact one is C)."""
    from cr_design.io import dumps, write_json, write_text_atomic

    if "shapes" not in doc:
        write_json(path, doc)
        return
    rest = dumps({k: v for k, v in doc.items() if k != "shapes"}).rstrip()[1:-1].strip("\n")
    lines = ",\n".join("    " + dumps(s, indent=None).rstrip("\n") for s in doc["shapes"])
    text = '{\n  "shapes": [\n' + lines + "\n  ]" + (",\n" + rest if rest else "") + "\n}\n"
    if path == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        write_text_atomic(path, text)


def _start(args) -> str:
    """The ``--start`` of an Exudyn run (refused with another model)."""
    from cr_design.models.exudyn.config import STARTS
    from cr_design.validate import choice

    if args.model != "exudyn":
        raise InputError(f"--start: only with --model exudyn (got --model {args.model})")
    return choice("--start", args.start, STARTS)


def _solve(model, design, direction: str):
    if not model.capabilities.friction and (any(r.friction_coefficient for r in design.routes) or direction != "wind"):
        raise InputError(f"--model {model.name}: this model has no friction (--direction, "
                         "tendon.friction_coefficient); use --model reduced")
    return model.solve(design, direction=direction)


def _sweep(model, design, ws, direction: str):
    if model.capabilities.sweep:  # the batched kernels where they cover the sweep (the same Shapes)
        from cr_design.models.batch.shapes import sweep_or_model

        return sweep_or_model(model, design, ws, direction)
    if design.tendon.friction_coefficient == 0.0:
        return [_solve(model, design.with_winding(float(w)), direction) for w in ws]
    # a model without a hysteresis sweep (Exudyn): each step on the slip branch of its own direction
    from cr_design.models.batch.shapes import step_directions

    steps = step_directions(ws, direction)
    if len(set(steps)) > 1:
        print(f"simulate: note: --model {model.name} does not model the tendon sticking after a reversal; each "
              "winding is solved on the slip branch of its direction", file=sys.stderr)
    note = {"stick": "not modelled: the slip branch of this step's direction"}
    return [replace(s, info={**s.info, **note}) for s in
            (_solve(model, design.with_winding(float(w)), d) for w, d in zip(ws, steps))]


def _reverses(shapes) -> bool:
    """Whether a sweep changes direction (its plot is then the hysteresis loop)."""
    dw = np.diff([s.winding_mm for s in shapes])
    dw = dw[dw != 0]
    return len(dw) > 1 and bool(np.any(np.sign(dw[1:]) != np.sign(dw[:-1])))


def _summary(shapes, out, errors=None) -> None:
    if len(shapes) == 1:
        s = shapes[0]
        print(f"model       {s.model}", file=out)
        several = s.tendon_tensions_N is not None and bool(s.design.tendons)
        print(f"winding     {' '.join(f'{w:g}' for w in s.design.windings_mm)} mm"
              f"{' (one per motor)' if s.design.n_motors > 1 else ''}", file=out)
        print(f"converged   {'yes' if s.converged else 'no'} ({s.message})", file=out)
        if several:  # one line per tendon: its motor and its tension
            for t, (r, tn) in enumerate(zip(s.design.routes, s.tensions_N)):
                print(f"tendon {t}    {tn:.4f} N (motor {r.motor}, offset {r.offset_mm:g} mm, ends at disc {r.end_disc})",
                      file=out)
        else:
            print(f"tension     {s.tension_N:.4f} N (antagonist {s.antagonist_tension_N:.4f} N)", file=out)
        if s.segment_tensions_N is not None and not several:
            print(f"pieces      {' '.join(f'{t:.4f}' for t in s.segment_tensions_N)} N, base to tip "
                  f"(mu = {s.design.tendon.friction_coefficient:g}, {s.info.get('direction', 'wind')})", file=out)
        print(f"tip         x = {s.tip_mm[0]:.3f} mm, y = {s.tip_mm[1]:.3f} mm, "
              f"angle = {math.degrees(s.disc_angle_rad[-1]):.2f} deg", file=out)
        print(f"solver      {s.iterations} iterations, {s.solve_ms:.2f} ms", file=out)
        if errors is not None:
            e = errors[0]
            print("error       -" if e is None else f"error       E = {e.E_percent:.3f} % (z = {e.z_mm2:.4g} mm^2)",
                  file=out)
        return
    ok = sum(s.converged for s in shapes)
    total_ms = sum(s.solve_ms for s in shapes)
    ws = [s.winding_mm for s in shapes]
    turns = [b for a, b, c in zip(ws, ws[1:], ws[2:]) if (b - a) * (c - b) < 0]  # reversals of a sweep
    path = "..".join(f"{w:g}" for w in [ws[0], *turns, ws[-1]])
    print(f"model       {shapes[0].model}, {len(shapes)} windings {path} mm, {ok} converged", file=out)
    print(f"solver      {sum(s.iterations for s in shapes)} iterations, {total_ms:.1f} ms in total", file=out)
    print(" w (mm)   T (N)    tip x (mm)  tip y (mm)  ok" + ("   E (%)" if errors is not None else ""), file=out)
    step = max(1, len(shapes) // 10)
    rows = list(range(0, len(shapes), step)) + ([len(shapes) - 1] if (len(shapes) - 1) % step else [])
    for i in rows:
        s = shapes[i]
        e = "" if errors is None else ("       -" if errors[i] is None else f"  {errors[i].E_percent:6.3f}")
        print(f"{s.winding_mm:7.2f}  {s.tension_N:7.4f}  {s.tip_mm[0]:10.3f}  {s.tip_mm[1]:10.3f}  "
              f"{'yes' if s.converged else 'NO ':3s}{e}", file=out)
    scored = [(e.E_percent, s.winding_mm) for s, e in zip(shapes, errors or []) if e is not None]
    if scored:
        best_e, best_w = min(scored)
        print(f"best        w = {best_w:g} mm, E = {best_e:.3f} %", file=out)
    if ok < len(shapes):
        bad = [s for s in shapes if not s.converged]
        print(f"failed      w = {', '.join(f'{s.winding_mm:g}' for s in bad[:10])}: {bad[0].message}", file=out)
    if not shapes:
        raise InputError("--sweep: no windings")

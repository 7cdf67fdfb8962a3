"""``cr-design hw ...``: drive the prototype (or its emulator) over a serial port.

Exit codes: 0 done, 1 a hardware fault (no port, no answer, unparseable reply, stall,
disconnect, timeout), 2 bad input (refused before anything moves), 130 interrupted (the motor
is stopped first). Every motion of ``wind`` / ``home`` / ``calibrate`` goes into ``--log``.
The procedures themselves live in `cr_design.hardware.procedures`; here the options are
parsed, the user is asked, and the outcome is printed.
"""

from __future__ import annotations

import signal
import sys

from cr_design.cli._common import finite_float, positive_float, positive_int
from cr_design.cli.hw_common import add_motion_options, controller, fail, motor_index, port_parser, sigterm_as_interrupt
from cr_design.errors import InputError


def register(sub) -> None:
    p = sub.add_parser("hw", help="drive the prototype's controller (or its emulator) over a serial port",
                       description="Drive the prototype: a gearmotor per motor (channel) winding its tendons, "
                       "through the cr-design controller protocol (docs/protocol.md).")
    from cr_design.cli import hw_measure, hw_wind
    from cr_design.cli._common import Parser

    hw_sub = p.add_subparsers(dest="hw_command", metavar="HW_COMMAND", parser_class=Parser)

    def usage(args) -> int:
        p.print_help()
        return 2

    p.set_defaults(func=usage)
    _add_emulate(hw_sub)
    q = hw_sub.add_parser("ports", help="list serial ports", description="List the serial ports of this machine.")
    q.set_defaults(func=run_ports)
    _add_status_stop_home(hw_sub)
    _add_calibrate(hw_sub)
    hw_wind.register(hw_sub)
    _add_firmware(hw_sub)
    hw_measure.register(hw_sub)


def _add_emulate(hw_sub) -> None:
    from cr_design.hardware.emulator import FAULT_KINDS

    q = hw_sub.add_parser("emulate", help="run a controller emulator on a pseudo-terminal",
                          description="Emulate the controller (motor, encoder, firmware logic) on a new "
                          "pseudo-terminal; the first line of output is its port. Serves until Ctrl-C.")
    q.add_argument("--motors", type=positive_int("--motors"), default=1, metavar="K",
                   help="motors (channels) of the emulated controller, 1..4 (default 1)")
    q.add_argument("--fault", default="none", choices=FAULT_KINDS, help="fault to inject (default none)")
    q.add_argument("--backend", default="python", choices=("python", "firmware"),
                   help="controller logic: the Python mirror, or the C firmware compiled for the host")
    q.add_argument("--every", type=positive_int("--every"), default=3, metavar="N",
                   help="drop/noise: every N-th reply is affected (default 3)")
    q.add_argument("--stall-after", type=positive_int("--stall-after"), default=400, metavar="COUNTS",
                   help="stall: the pulley jams after this many counts of a move (default 400)")
    q.add_argument("--disconnect-after", type=positive_int("--disconnect-after"), default=300, metavar="MS",
                   help="disconnect: the port vanishes this long after the first move began (default 300)")
    from cr_design.cli import hw_truth

    hw_truth.add_arguments(q)
    q.set_defaults(func=run_emulate)


def _add_firmware(hw_sub) -> None:
    from cr_design.hardware.firmware import BRIDGES

    q = hw_sub.add_parser("firmware", help="build the controller's firmware for a design's motors (avr-gcc)",
                          description="Build the ATmega328P firmware (firmware/, avr-gcc) for the motors of DESIGN "
                          "(or --motors K): an ELF and, with avr-objcopy, the HEX to flash.")
    q.add_argument("design", nargs="?", help="design file (JSON); its motors K (default 1)")
    q.add_argument("--motors", type=positive_int("--motors"), metavar="K", help="motors, instead of a design's")
    q.add_argument("--bridge", default="TB6612FNG", choices=BRIDGES, help="H-bridge (default TB6612FNG)")
    q.add_argument("--out", required=True, metavar="DIR", help="folder for cr_controller_mK.elf / .hex")
    q.set_defaults(func=run_firmware)


def _add_status_stop_home(hw_sub) -> None:
    q = port_parser(hw_sub, "status", "print the controller's identity and state", "Read ID and STAT (nothing moves).")
    q.add_argument("--calibration", metavar="FILE", help="calibration file, to show the winding in mm")
    q.set_defaults(func=run_status)

    q = port_parser(hw_sub, "stop", "stop the motor and clear a fault", "Send STOP: brake the motor, clear a fault.")
    q.set_defaults(func=run_stop)

    q = port_parser(hw_sub, "home", "move back to the straight rod (position 0), or set it",
                     "Move to position 0 (the straight rod). With --zero, nothing moves: the current "
                     "position becomes 0 (straighten the rod by hand first).")
    q.add_argument("--zero", action="store_true", help="set the current position as 0 instead of moving")
    q.add_argument("--motor", type=motor_index, metavar="M", help="only this motor (0-based; default: every motor)")
    q.add_argument("--calibration", metavar="FILE", help="calibration file (for the log)")
    add_motion_options(q)
    q.set_defaults(func=run_home)


def _add_calibrate(hw_sub) -> None:
    q = port_parser(hw_sub, "calibrate", "measure the pulley and write a calibration file",
                     "Turn the pulley --turns output revolutions, then take the tendon length that was "
                     "wound in (--measured, or asked for) and write the pulley radius and direction to "
                     "--out; the pulley then returns. With --pulley-radius nothing moves: the file is "
                     "written from the given values.", port_required=False)
    q.add_argument("--out", required=True, metavar="FILE", help="calibration file to write (JSON)")
    q.add_argument("--turns", type=positive_float("--turns"), default=1.0, metavar="T",
                   help="output revolutions to turn, at most 5 (default 1)")
    q.add_argument("--measured", type=finite_float("--measured"), metavar="MM",
                   help="tendon length wound in during the turns (negative: paid out); asked when absent")
    q.add_argument("--pulley-radius", type=positive_float("--pulley-radius"), metavar="MM",
                   help="write this radius without moving")
    q.add_argument("--counts-per-rev", type=positive_float("--counts-per-rev"), metavar="C",
                   help="encoder counts per output revolution (default 12 x 248.98 = 2987.76)")
    q.add_argument("--direction", type=int, choices=(1, -1), help="with --pulley-radius: +1 or -1 (default +1)")
    q.add_argument("--motor", type=motor_index, default=0, metavar="M",
                   help="the motor (0-based channel) whose pulley is measured; written into the file (default 0)")
    add_motion_options(q, "motions")
    q.set_defaults(func=run_calibrate)


# -- sub-commands ----------------------------------------------------------------------------
def run_emulate(args) -> int:
    from cr_design.hardware.emulator import Emulator, FaultConfig

    fault = FaultConfig(kind=args.fault, every=args.every, stall_after_counts=args.stall_after,
                        disconnect_after_ms=args.disconnect_after)
    from cr_design.cli.hw_truth import camera

    emu = Emulator(fault, backend=args.backend, camera=camera(args), n_motors=args.motors)
    port = emu.open()
    print(port, flush=True)
    motors = f"{args.motors} motors, " if args.motors > 1 else ""
    print(f"emulating a CRCTL controller on {port} ({motors}fault: {args.fault}, logic: {args.backend}); "
          "Ctrl-C to stop", file=sys.stderr, flush=True)

    def handler(signum, frame):
        emu.request_stop()

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        emu.serve()
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        emu.stop()
    if emu.disconnected:
        print(f"emulator: port {port} closed (fault: disconnect)", file=sys.stderr)
    return 0


def run_ports(args) -> int:
    from serial.tools import list_ports

    ports = sorted(list_ports.comports(), key=lambda p: p.device)
    if not ports:
        print("no serial ports found (an emulator's /dev/pts/N is not listed: use the path it prints)")
        return 0
    for p in ports:
        print(f"{p.device}\t{p.description}\t{p.hwid}")
    return 0


def run_status(args) -> int:
    from cr_design.hardware.driver import HardwareError
    from cr_design.hardware.pulley import load_pulley

    cal = load_pulley(args.calibration)
    try:
        with controller(args, stop_on_exit=False) as ctl:
            sts = [ctl.status(m) for m in range(ctl.n_motors)]
    except HardwareError as exc:
        return fail(exc)
    ident = ctl.identity
    print(f"controller     {ident.name} firmware {ident.firmware_version}, protocol {ident.protocol_version} on {args.port}"
          + (f", {ctl.n_motors} motors" if ctl.n_motors > 1 else ""))
    for m, st in enumerate(sts):
        if ctl.n_motors > 1:
            print(f"motor {m}")
        print(f"state          {st.state.name}" + (f" (fault: {st.fault.name})" if st.fault else ""))
        print(f"position       {st.position_counts} counts = {cal.counts_to_mm(st.position_counts):.3f} mm winding")
        print(f"target         {st.target_counts} counts = {cal.counts_to_mm(st.target_counts):.3f} mm winding")
        print(f"duty           {st.pwm}/255")
    return 0


def run_stop(args) -> int:
    from cr_design.hardware.driver import HardwareError

    try:
        with controller(args) as ctl:
            ctl.stop()
            st = ctl.status()
    except HardwareError as exc:
        return fail(exc)
    print(f"stopped at {st.position_counts} counts (state {st.state.name})")
    return 0


def run_home(args) -> int:
    from cr_design.hardware.driver import HardwareError
    from cr_design.hardware.procedures import home
    from cr_design.hardware.pulley import load_pulley

    cal = load_pulley(args.calibration)
    try:
        with sigterm_as_interrupt(), controller(args) as ctl:
            motors = range(ctl.n_motors) if args.motor is None else [ctl.check_channel(args.motor)]
            name = (lambda m: f"motor {m}: ") if ctl.n_motors > 1 else (lambda m: "")
            for m in motors:
                if args.zero:
                    st = ctl.status(m)
                    ctl.zero(m)
                    print(f"{name(m)}position {st.position_counts} counts is now 0 (the straight rod)")
                    continue
                res = home(ctl, cal, timeout_s=args.timeout, log=args.log, motor=m)
                print(f"{name(m)}home: at {res.reached_counts} counts ({res.duration_s:.2f} s)")
    except HardwareError as exc:
        return fail(exc)
    return 0


def run_calibrate(args) -> int:
    from cr_design.cli._common import output_path
    from cr_design.hardware.driver import HardwareError
    from cr_design.hardware.procedures import MAX_CALIBRATION_TURNS, calibrate_pulley
    from cr_design.hardware.pulley import DEFAULT_COUNTS_PER_REV, Calibration, radius_from_measurement

    out = output_path("--out", args.out)
    cpr = args.counts_per_rev or DEFAULT_COUNTS_PER_REV
    if args.pulley_radius is not None:
        cal = Calibration(args.pulley_radius, cpr, args.direction or 1)
        cal.save(out, motor=args.motor)
        print(f"wrote {out}: pulley radius {cal.pulley_radius_mm:g} mm, {cal.counts_per_output_rev:g} counts/rev, "
              f"direction {cal.direction:+d}")
        return 0
    if args.port is None:
        raise InputError("--port: required unless --pulley-radius is given")
    if args.direction is not None:
        raise InputError("--direction: only with --pulley-radius (a measurement finds the direction)")
    if args.turns > MAX_CALIBRATION_TURNS:
        raise InputError(f"--turns: must be <= {MAX_CALIBRATION_TURNS:g}, got {args.turns:g}")
    if args.measured is not None:
        radius_from_measurement(args.measured, args.turns)  # refuse a bad value before moving
    elif not sys.stdin.isatty():
        raise InputError("--measured: required when the input is not a terminal (nothing to ask)")

    def measured(turned: float, counts: int) -> float:
        print(f"turned {turned:.4f} output revolutions ({counts} counts)")
        return args.measured if args.measured is not None else _ask_length()

    try:
        with sigterm_as_interrupt(), controller(args) as ctl:
            ctl.check_channel(args.motor)
            cal = calibrate_pulley(ctl, args.turns, measured, counts_per_rev=cpr, timeout_s=args.timeout, log=args.log,
                                   motor=args.motor)
    except HardwareError as exc:
        return fail(exc)
    cal.save(out, motor=args.motor)
    print(f"wrote {out}: pulley radius {cal.pulley_radius_mm:.4f} mm, {cpr:g} counts/rev, direction {cal.direction:+d} "
          f"({cal.counts_per_mm:.3f} counts per mm)")
    return 0


def _ask_length(tries: int = 3) -> float:
    import math

    for _ in range(tries):
        try:
            text = input("tendon length wound in during the turns, mm (negative if it was paid out): ")
        except EOFError:
            break
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if math.isfinite(v) and v != 0:
            return v
        print(f"expected a non-zero number of mm, got {text!r}", file=sys.stderr)
    raise InputError("--measured: no valid length given (a non-zero number of mm)")


def run_firmware(args) -> int:
    from cr_design.hardware.firmware import build_avr_firmware

    if args.design is not None and args.motors is not None:
        raise InputError("--motors: give a design or --motors, not both")
    k = args.motors or 1
    if args.design is not None:
        from cr_design.io import load_design

        from cr_design.hardware.firmware import AVR_MAX_MOTORS

        k = load_design(args.design).n_motors
        if k > AVR_MAX_MOTORS:
            raise InputError(f"design: {args.design} has {k} motors; the ATmega328P board drives 1..{AVR_MAX_MOTORS} "
                             "(hw emulate --motors takes up to 4)")
    try:
        elf = build_avr_firmware(args.out, n_motors=k, bridge=args.bridge)
    except RuntimeError as exc:
        return fail(exc)
    hexfile = elf.with_suffix(".hex")
    print(f"built {elf}" + (f" and {hexfile}" if hexfile.is_file() else "") + f": {k} motor(s), {args.bridge}")
    return 0

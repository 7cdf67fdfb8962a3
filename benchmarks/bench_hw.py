"""Benchmark the hardware path over the emulator's pseudo-terminal; print the figures.

Printed: the request round-trip time (STAT) through pyserial and the pty, per backend (the
Python mirror and the C firmware logic via ctypes); the time and final error of a wind to each
published design's winding (5 mm pulley); the recovery cost of lost replies; and the time from
the start of a move to the stall fault and to a disconnect being reported.

    python benchmarks/bench_hw.py
    python benchmarks/bench_hw.py --requests 1000 --designs table2_circle table4_b03
"""

from __future__ import annotations

import argparse
import statistics
import time


def _round_trips(backend: str, n: int) -> list[float]:
    from cr_design.hardware.driver import Controller
    from cr_design.hardware.emulator import Emulator

    with Emulator(backend=backend) as emu, Controller(emu.port) as ctl:
        out = []
        for _ in range(n):
            t = time.perf_counter()
            ctl.status()
            out.append((time.perf_counter() - t) * 1e3)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--requests", type=int, default=300)
    ap.add_argument("--designs", nargs="*", default=["table2_circle", "table2_lemniscate", "table3_hf", "table4_b03"])
    args = ap.parse_args()

    from cr_design.hardware.pulley import Calibration
    from cr_design.hardware.driver import Controller, HardwareError
    from cr_design.hardware.emulator import Emulator, FaultConfig
    from cr_design.hardware.firmware import host_compiler
    from cr_design.hardware.limits import counts_range
    from cr_design.hardware.motion import move_winding
    from cr_design.io import data_path, load_design

    print(f"STAT round trip over the pty ({args.requests} requests)")
    for backend in ["python"] + (["firmware"] if host_compiler() else []):
        rt = sorted(_round_trips(backend, args.requests))
        print(f"  {backend:<9} median {statistics.median(rt):.2f} ms   p95 {rt[int(0.95 * len(rt))]:.2f} ms   "
              f"max {rt[-1]:.2f} ms")

    cal = Calibration()
    print("\nwind to the published winding (5 mm pulley, 2987.76 counts/rev, emulated Pololu 3078)")
    print(f"  {'design':<20} {'w mm':>7} {'counts':>7} {'reached':>8} {'error mm':>9} {'time s':>7}")
    for name in args.designs:
        d = load_design(data_path("designs", f"{name}.json"))
        with Emulator() as emu, Controller(emu.port) as ctl:
            res = move_winding(ctl, cal, d.winding_mm, limits_counts=counts_range(d, cal))
        print(f"  {name:<20} {d.winding_mm:7.2f} {res.commanded_counts:7d} {res.reached_counts:8d} "
              f"{res.reached_winding_mm - d.winding_mm:9.4f} {res.duration_s:7.2f}")

    print("\nfaults")
    for kind in ["drop", "noise"]:
        with Emulator(FaultConfig(kind, every=3)) as emu, Controller(emu.port) as ctl:
            t = time.perf_counter()
            ctl.move_to(2000)
            ctl.wait_idle(30)
            print(f"  {kind:<10} every 3rd reply: move of 2000 counts in {time.perf_counter() - t:.2f} s, "
                  f"{ctl.retried} retries")
    for kind, cfg in [("stall", FaultConfig("stall", stall_after_counts=500)),
                      ("disconnect", FaultConfig("disconnect", disconnect_after_ms=300))]:
        with Emulator(cfg) as emu:
            t = time.perf_counter()
            try:
                with Controller(emu.port) as ctl:
                    t = time.perf_counter()
                    ctl.move_to(10000)
                    ctl.wait_idle(30)
            except HardwareError as exc:
                print(f"  {kind:<10} reported {time.perf_counter() - t:.2f} s after the move began: {exc.kind}")
    for kind in ["silent", "garbage"]:
        with Emulator(kind) as emu:
            t = time.perf_counter()
            try:
                with Controller(emu.port):
                    pass
            except HardwareError as exc:
                print(f"  {kind:<10} reported after {time.perf_counter() - t:.2f} s: {exc.kind}")


if __name__ == "__main__":
    main()

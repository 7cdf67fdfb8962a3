"""The real firmware logic (firmware/src/*.c) compiled for the host and loaded with ctypes.

``FirmwareLogic`` has the interface of `ControllerLogic`
(``handle_line``, ``tick``), so the emulator can run the C code that goes onto the board behind
its pseudo-terminal. It needs a source checkout (the firmware/ folder) and gcc (or ``$CC``).
Both the host library and the board's firmware (`build_avr_firmware`, avr-gcc) are built for
K motors (``-DCTL_MOTORS=K``): the host library for 1..`MAX_MOTORS`, the ATmega328P for 1 or 2.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from cr_design.errors import InputError
from cr_design.hardware.protocol import MAX_FRAME, MAX_MOTORS

#: The firmware folder of a source checkout.
FIRMWARE_DIR = Path(__file__).resolve().parents[2] / "firmware"
#: The C files that hold the controller logic (no AVR code).
LOGIC_SOURCES = ("src/protocol.c", "src/controller.c")
#: The C files of the board's firmware.
AVR_SOURCES = ("src/main.c", *LOGIC_SOURCES)
#: Most motors the ATmega328P board drives (its pins: two bridge channels, two encoders).
AVR_MAX_MOTORS = 2
#: The H-bridges main.c drives (``-DBRIDGE_DRV8833`` for the second).
BRIDGES = ("TB6612FNG", "DRV8833")


def check_motors(n_motors: int, most: int = MAX_MOTORS, field: str = "--motors") -> int:
    """``n_motors`` if it is an integer in 1..most; InputError naming ``field`` otherwise."""
    if isinstance(n_motors, bool) or not isinstance(n_motors, int) or not 1 <= n_motors <= most:
        raise InputError(f"{field}: must be an integer in 1..{most}, got {n_motors!r}")
    return n_motors


def host_compiler() -> str | None:
    """The host C compiler (``$CC`` or gcc / cc on PATH), or None."""
    cc = os.environ.get("CC")
    if cc and shutil.which(cc):
        return cc
    return shutil.which("gcc") or shutil.which("cc")


def _cache_dir() -> Path:
    """A per-user folder for the compiled library (never a shared /tmp path that others could plant)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    folder = Path(base) / "cr_design"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        return folder
    except OSError:
        return Path(tempfile.mkdtemp(prefix="cr_design_fw_"))


def build_host_library(out_dir: str | os.PathLike | None = None, n_motors: int = 1) -> Path:
    """Compile the controller logic into a shared library; its path (cached by source hash and K).

    Args:
        out_dir: folder for the library; default ``$XDG_CACHE_HOME/cr_design`` (``~/.cache``).
        n_motors: motors (channels) of the build, 1..`MAX_MOTORS`.
    """
    check_motors(n_motors)
    srcs = [FIRMWARE_DIR / s for s in LOGIC_SOURCES]
    if not all(p.is_file() for p in srcs):
        raise InputError(f"--backend firmware: needs the firmware sources in {FIRMWARE_DIR} (a source checkout)")
    cc = host_compiler()
    if cc is None:
        raise InputError("--backend firmware: no C compiler found (install gcc or set CC)")
    digest = hashlib.sha256()
    for p in srcs + sorted((FIRMWARE_DIR / "src").glob("*.h")):
        digest.update(p.read_bytes())
    folder = Path(out_dir) if out_dir is not None else _cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / f"cr_design_fw_{digest.hexdigest()[:16]}_m{n_motors}.so"
    if out.is_file():
        return out
    tmp = out.with_suffix(f".{os.getpid()}.tmp")
    cmd = [cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC", f"-DCTL_MOTORS={n_motors}",
           "-o", str(tmp), *map(str, srcs)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling the firmware logic failed:\n{' '.join(cmd)}\n{proc.stderr}")
    os.replace(tmp, out)
    return out


def build_avr_firmware(out_dir: str | os.PathLike, n_motors: int = 1, bridge: str = "TB6612FNG") -> Path:
    """Build the board's firmware (ATmega328P at 16 MHz, avr-gcc) for K motors; the ELF's path.

    Args:
        out_dir: folder for ``cr_controller_m{K}.elf`` (and ``.hex`` when avr-objcopy is there).
        n_motors: motors, 1..`AVR_MAX_MOTORS`.
        bridge: one of `BRIDGES`.

    Raises:
        InputError: a bad motor count or bridge, no avr-gcc, or no firmware sources.
        RuntimeError: the compiler failed (its message).
    """
    check_motors(n_motors, AVR_MAX_MOTORS)
    if bridge not in BRIDGES:
        raise InputError(f"--bridge: must be one of {', '.join(BRIDGES)}, got {bridge!r}")
    srcs = [FIRMWARE_DIR / s for s in AVR_SOURCES]
    if not all(p.is_file() for p in srcs):
        raise InputError(f"firmware: needs the firmware sources in {FIRMWARE_DIR} (a source checkout)")
    avr_gcc = shutil.which("avr-gcc")
    if avr_gcc is None:
        raise InputError("firmware: avr-gcc not found (apt-get install gcc-avr avr-libc)")
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    elf = folder / f"cr_controller_m{n_motors}.elf"
    cmd = [avr_gcc, "-mmcu=atmega328p", "-DF_CPU=16000000UL", "-Os", "-std=c99", "-Wall", "-Wextra", "-Werror",
           "-ffunction-sections", "-fdata-sections", "-Wl,--gc-sections", f"-DCTL_MOTORS={n_motors}",
           *(["-DBRIDGE_DRV8833"] if bridge == "DRV8833" else []), "-o", str(elf), *map(str, srcs)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"building the firmware failed:\n{' '.join(cmd)}\n{proc.stderr}")
    objcopy = shutil.which("avr-objcopy")
    if objcopy:
        subprocess.run([objcopy, "-O", "ihex", "-R", ".eeprom", str(elf), str(elf.with_suffix(".hex"))], check=True)
    return elf


class FirmwareLogic:
    """The compiled firmware logic behind the ControllerLogic interface.

    Args:
        library: a library from `build_host_library`, or None to build one for ``n_motors``.
        n_motors: motors of the build (checked against the library's ``CTL_MOTORS``).
    """

    def __init__(self, library: str | os.PathLike | None = None, n_motors: int = 1) -> None:
        lib = ctypes.CDLL(str(library or build_host_library(n_motors=n_motors)))
        lib.ctl_size.restype = ctypes.c_uint16
        lib.ctl_motors.restype = ctypes.c_uint8
        if lib.ctl_motors() != n_motors:
            raise InputError(f"--motors: the firmware library {library} is built for {lib.ctl_motors()} motor(s), "
                             f"not {n_motors}")
        self.n_motors = n_motors
        lib.ctl_init.argtypes = [ctypes.c_void_p]
        lib.ctl_tick.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_int32), ctypes.POINTER(ctypes.c_int16)]
        lib.ctl_tick.restype = None
        self._raw = (ctypes.c_int32 * n_motors)()
        self._duty = (ctypes.c_int16 * n_motors)()
        lib.ctl_handle_line.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_uint16, ctypes.c_char_p]
        lib.ctl_handle_line.restype = ctypes.c_uint8
        self._lib = lib
        self._state = ctypes.create_string_buffer(lib.ctl_size())
        self._out = ctypes.create_string_buffer(MAX_FRAME + 8)
        lib.ctl_init(self._state)

    def handle_line(self, line: bytes) -> bytes | None:
        """Execute one received line (without the newline); the reply frame or None."""
        buf = ctypes.create_string_buffer(bytes(line), len(line) + 1)
        n = self._lib.ctl_handle_line(self._state, buf, min(len(line), 0xFFFF), self._out)
        return self._out.raw[:n] if n else None

    def tick(self, raw_counts: int) -> int:
        """One 1 ms tick with the raw encoder count; the duty, -255..255 (one motor)."""
        if self.n_motors != 1:
            raise ValueError(f"tick: the controller has {self.n_motors} motors; use tick_all")
        return self.tick_all((raw_counts,))[0]

    def tick_all(self, raw_counts: tuple[int, ...] | list[int]) -> list[int]:
        """One 1 ms tick with every motor's raw encoder count (length K); the K duties, -255..255."""
        if len(raw_counts) != self.n_motors:
            raise ValueError(f"raw_counts: expected {self.n_motors} counts, got {len(raw_counts)}")
        for i, v in enumerate(raw_counts):
            self._raw[i] = int(v)
        self._lib.ctl_tick(self._state, self._raw, self._duty)
        return list(self._duty)

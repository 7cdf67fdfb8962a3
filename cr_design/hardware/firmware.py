"""The real firmware logic (firmware/src/*.c) compiled for the host and loaded with ctypes.

``FirmwareLogic`` has the interface of `ControllerLogic`
(``handle_line``, ``tick``), so the emulator can run the C code that goes onto the board behind
its pseudo-terminal. It needs a source checkout (the firmware/ folder) and gcc (or ``$CC``).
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
from cr_design.hardware.protocol import MAX_FRAME

#: The firmware folder of a source checkout.
FIRMWARE_DIR = Path(__file__).resolve().parents[2] / "firmware"
#: The C files that hold the controller logic (no AVR code).
LOGIC_SOURCES = ("src/protocol.c", "src/controller.c")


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


def build_host_library(out_dir: str | os.PathLike | None = None) -> Path:
    """Compile the controller logic into a shared library; its path (cached by source hash).

    Args:
        out_dir: folder for the library; default ``$XDG_CACHE_HOME/cr_design`` (``~/.cache``).
    """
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
    out = folder / f"cr_design_fw_{digest.hexdigest()[:16]}.so"
    if out.is_file():
        return out
    tmp = out.with_suffix(f".{os.getpid()}.tmp")
    cmd = [cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC",
           "-o", str(tmp), *map(str, srcs)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling the firmware logic failed:\n{' '.join(cmd)}\n{proc.stderr}")
    os.replace(tmp, out)
    return out


class FirmwareLogic:
    """The compiled firmware logic behind the ControllerLogic interface."""

    def __init__(self, library: str | os.PathLike | None = None) -> None:
        lib = ctypes.CDLL(str(library or build_host_library()))
        lib.ctl_size.restype = ctypes.c_uint16
        lib.ctl_init.argtypes = [ctypes.c_void_p]
        lib.ctl_tick.argtypes = [ctypes.c_void_p, ctypes.c_int32]
        lib.ctl_tick.restype = ctypes.c_int16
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
        """One 1 ms tick with the raw encoder count; the duty, -255..255."""
        return int(self._lib.ctl_tick(self._state, raw_counts))

"""Reading user files safely: one helper behind every reader (designs, CSVs, logs, calibrations).

A user file may be anything: a spreadsheet's UTF-16 export, a binary file renamed ``.json``, a
gigabyte log, a JSON nested ten thousand levels deep. `read_text` and `read_json`
answer every such file with an [`InputError`][cr_design.errors.InputError] whose one line names the file
and what is wrong, so the command line exits with code 2 instead of a traceback.

Accepted: UTF-8 text, with or without a byte-order mark (BOM). Refused: files over a size cap
(`MAX_TEXT_BYTES` unless the caller says otherwise), UTF-16 and UTF-32 (named as such, with
the fix), binary files (NUL bytes), text that is not valid UTF-8 (the offset of the first bad byte
is given), folders, unreadable paths, and JSON nested deeper than `MAX_JSON_DEPTH` or with
numbers Python refuses (integers of more than 4300 digits).
"""

from __future__ import annotations

import codecs
import json
import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from cr_design.errors import InputError

#: Largest text file read by default, bytes (16 MiB: a design is a few hundred bytes, a log of
#: ten thousand records a few MB).
MAX_TEXT_BYTES = 16 * 2**20
#: Deepest nesting of arrays and objects accepted in a JSON file (a design needs 3).
MAX_JSON_DEPTH = 32

_UTF16_32 = (
    (codecs.BOM_UTF32_LE, "UTF-32"), (codecs.BOM_UTF32_BE, "UTF-32"),
    (codecs.BOM_UTF16_LE, "UTF-16"), (codecs.BOM_UTF16_BE, "UTF-16"),
)
_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.DOTALL)


def _size_text(n: int) -> str:
    return f"{n / 2**20:.1f} MiB" if n >= 2**20 else f"{n} bytes"


def read_bytes(path: str | os.PathLike, what: str = "file", max_bytes: int = MAX_TEXT_BYTES) -> bytes:
    """The bytes of a user file, at most ``max_bytes``; InputError (naming ``what`` and the file) otherwise.

    Args:
        path: the file.
        what: what the file is, for the message (``design``, ``--points``, ``log``).
        max_bytes: size cap, bytes.
    """
    p = Path(path)
    try:
        if p.is_dir():
            raise InputError(f"{what}: {str(p)!r} is a folder; expected a file")
        with open(p, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except FileNotFoundError:
        raise InputError(f"{what}: no such file: {str(p)!r}") from None
    except OSError as exc:
        raise InputError(f"{what}: cannot read {str(p)!r}: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        raise InputError(f"{what}: {str(p)!r} is too large (over {_size_text(max_bytes)}; the limit for this file)")
    return data


def decode_text(data: bytes, name: str, what: str = "file") -> str:
    """UTF-8 text of ``data`` (a UTF-8 BOM is dropped); InputError for UTF-16/32, binary or bad UTF-8.

    Args:
        data: the file's bytes.
        name: the file's name, for the message.
        what: what the file is, for the message.
    """
    for bom, enc in _UTF16_32:
        if data.startswith(bom):
            raise InputError(f"{what}: {name!r} is {enc} text; save it as UTF-8")
    if b"\x00" in data:
        head = data[:4096]
        if len(head) >= 4 and (head[1::2].count(0) > len(head) // 4 or head[0::2].count(0) > len(head) // 4):
            raise InputError(f"{what}: {name!r} looks like UTF-16 text without a byte-order mark; save it as UTF-8")
        raise InputError(f"{what}: {name!r} is a binary file (it contains NUL bytes); expected UTF-8 text")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"{what}: {name!r} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); save it as UTF-8"
        ) from None


def read_text(path: str | os.PathLike, what: str = "file", max_bytes: int = MAX_TEXT_BYTES) -> str:
    """The UTF-8 text of a user file (see the module docstring for what is refused)."""
    return decode_text(read_bytes(path, what, max_bytes), str(path), what)


def json_depth(text: str) -> int:
    """Deepest nesting of ``[`` and ``{`` in JSON text (brackets inside strings do not count).

    Linear in the text's length (vectorized), so a deep or huge file is measured before it is parsed.
    """
    raw = _STRING.sub(b"", text.encode("utf-8", "surrogatepass"))
    arr = np.frombuffer(raw, dtype=np.uint8)
    if arr.size == 0:
        return 0
    step = np.isin(arr, (ord("["), ord("{"))).astype(np.int64) - np.isin(arr, (ord("]"), ord("}"))).astype(np.int64)
    return int(max(0, np.cumsum(step).max()))


def loads_json(text: str, name: str, what: str = "file", max_depth: int = MAX_JSON_DEPTH) -> Any:
    """Parse JSON text of the file ``name``; InputError naming the file for bad or too deep JSON."""
    depth = json_depth(text)
    if depth > max_depth:
        raise InputError(f"{what}: {name!r} is nested {depth} levels deep; at most {max_depth} are allowed")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{what}: {name} is not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})") from None
    except (ValueError, RecursionError) as exc:  # e.g. an integer of more than 4300 digits
        raise InputError(f"{what}: {name} is not valid JSON ({str(exc).split(';')[0]})") from None


def read_json(path: str | os.PathLike, what: str = "file", max_bytes: int = MAX_TEXT_BYTES,
              max_depth: int = MAX_JSON_DEPTH) -> Any:
    """Parse a JSON file; any problem is an InputError that names the file."""
    return loads_json(read_text(path, what, max_bytes), str(path), what, max_depth)

"""Optional C code generation for the fast path (``ReducedConfig(codegen=True)``).

CasADi writes C code for a function; the system C compiler (``$CC`` or ``cc``) turns it into a
shared library that is loaded with ``casadi.external``. The library is cached on disk under
``$CR_DESIGN_CACHE`` (default ``~/.cache/cr_design``), keyed by a hash of the generated source,
so every process (optimizer workers included) compiles a topology at most once per machine. The
compiled residual is about four times faster than CasADi's virtual machine; the Newton Jacobian
is then taken by forward differences of the compiled residual (its own C code would take minutes
to compile). Without a compiler the CasADi functions are used unchanged.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray


def cache_dir() -> Path:
    """Where compiled libraries are kept."""
    root = os.environ.get("CR_DESIGN_CACHE") or str(Path.home() / ".cache" / "cr_design")
    return Path(root) / "casadi"


def compiler() -> str | None:
    """The C compiler's path, or None."""
    return shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")


def compile_function(fn: Any, timeout_s: float = 900.0) -> Any:
    """``fn`` as compiled C (from the disk cache if it is there); ``fn`` itself if that fails."""
    import casadi as cs

    cc = compiler()
    if cc is None:
        return fn
    out = cache_dir()
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out) as tmp:
        name = fn.name()
        cg = cs.CodeGenerator(f"{name}.c", {"with_header": False})
        cg.add(fn)
        cg.generate(tmp + os.sep)
        source = Path(tmp, f"{name}.c")
        digest = hashlib.sha256(source.read_bytes() + cs.__version__.encode()).hexdigest()[:20]
        lib = out / f"{name}_{digest}.so"
        if not lib.exists():
            built = Path(tmp, f"{name}.so")
            try:
                subprocess.run([cc, "-O1", "-shared", "-fPIC", str(source), "-o", str(built)], check=True,
                               capture_output=True, timeout=timeout_s)
            except (OSError, subprocess.SubprocessError):
                return fn
            os.replace(built, lib)  # atomic: concurrent processes see a whole library or none
    return cs.external(name, str(lib))


class ForwardDifferenceJacobian:
    """``jac(z, *args)`` by forward differences of ``resid(z, *args)`` (n + 1 evaluations)."""

    def __init__(self, resid: Any, step: float = 1e-7) -> None:
        self.resid = resid
        self.step = step

    def __call__(self, z: NDArray[np.float64], *args: Any) -> NDArray[np.float64]:
        z = np.asarray(z, dtype=float)
        r0 = np.asarray(self.resid(z, *args)).ravel()
        out = np.empty((len(r0), len(z)))
        for i in range(len(z)):
            h = self.step * max(1.0, abs(z[i]))
            zi = z.copy()
            zi[i] += h
            out[:, i] = (np.asarray(self.resid(zi, *args)).ravel() - r0) / h
        return out

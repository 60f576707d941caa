"""Shared libraries of C code compiled once and cached on disk, one per source.

A library lives under ``$STO_CACHE`` (default ``~/.cache/sto``), named by the hash of its
code; the code ends with a comment naming the compiler flags, so the flags are part of
the name. One process compiles, the others wait on its lock (parallel jobs of a workflow
start together). Kept free of numba, scipy and CasADi: the compiled kernels of a warm
solve load through here (:mod:`sto.core.kernels`).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["CompileError", "cache_dir", "cached_library"]


class CompileError(OSError):
    """The C compiler ran and failed (its message in ``stderr``)."""

    def __init__(self, message: str, stderr: str = ""):
        super().__init__(message)
        self.stderr = stderr


def cache_dir() -> Path:
    """The cache directory: ``$STO_CACHE``, else ``~/.cache/sto``."""
    return Path(os.environ.get("STO_CACHE", Path.home() / ".cache" / "sto"))


def cached_library(src: str, prefix: str, opt: str) -> Path:
    """The shared library of the C code ``src`` under :func:`cache_dir`, named by the hash
    of the code (which ends with its flags ``opt``), compiled where missing.

    ``opt``: the compiler flags, separated by spaces (``"-O2"``, ``"-O2 -ffp-contract=off"``).
    Raises OSError where no C compiler runs, :class:`CompileError` (an OSError too) where
    the code does not compile.
    """
    cache = cache_dir()
    key = hashlib.sha1(src.encode()).hexdigest()[:16]
    lib = cache / f"{prefix}_{key}.so"
    if not lib.exists():
        from filelock import FileLock  # only where a library is built (~0.05 s to import)

        cache.mkdir(parents=True, exist_ok=True)
        with FileLock(cache / f".{prefix}_{key}.lock"):
            if not lib.exists():
                _build(src, lib, cache, opt)
    return lib


def _build(src: str, lib: Path, cache: Path, opt: str) -> None:
    """Compile ``src`` into the shared library ``lib`` (atomic rename into place)."""
    import subprocess  # here: a warm process builds nothing and imports neither
    import tempfile

    with tempfile.TemporaryDirectory(dir=cache) as tmp:
        c_file = Path(tmp) / "steps.c"
        c_file.write_text(src)
        out = Path(tmp) / "steps.so"
        cc = os.environ.get("CC", "cc")
        try:
            subprocess.run(
                [cc, *opt.split(), "-shared", "-fPIC", str(c_file), "-o", str(out)],
                check=True,
                capture_output=True,
            )
        except subprocess.CalledProcessError as exc:
            err = exc.stderr.decode(errors="replace") if exc.stderr else ""
            raise CompileError(f"{cc} failed on {lib.name} (exit {exc.returncode})", err) from exc
        os.replace(out, lib)  # atomic: a reader never sees a partial file

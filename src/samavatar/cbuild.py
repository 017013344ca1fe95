"""Compile a C source of this package into a shared library, once, and cache it.

Both native parts (the simulator's inner loops, :mod:`samavatar.sim.native`, and the onboard
stack's numerics, :mod:`samavatar.control.native`) are plain C files shipped with the package
and compiled on first use with the system's C compiler (``$CC``, Python's, ``cc`` or ``gcc``).
The library is cached in ``$SAMAVATAR_CACHE`` or ``~/.cache/samavatar/native`` under a hash of
everything that goes into it (sources, headers, flags, versions), so a changed source or an
upgraded dependency builds a new one; the file is put in place atomically (parallel workers may
build at once).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path


class BuildError(RuntimeError):
    """The library cannot be built here (the reason is the message)."""


def field_slices(fields: Iterable[tuple[str, int]]) -> tuple[dict[str, slice], int]:
    """Where each named field (name, size) lies in a flat float64 array that C reads by offset,
    and the array's size."""
    at, n = {}, 0
    for name, size in fields:
        at[name] = slice(n, n + size)
        n += size
    return at, n


def cache_dir() -> Path:
    root = os.environ.get("SAMAVATAR_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache"), "samavatar"
    )
    return Path(root) / "native"


def compiler() -> str:
    for cand in (os.environ.get("CC"), (sysconfig.get_config_var("CC") or "").split(" ")[0], "cc", "gcc"):
        if cand and shutil.which(cand):
            return str(shutil.which(cand))
    raise BuildError("no C compiler (cc) found: install gcc, or set CC")


def compile_library(stem: str, files: dict[str, str], main: str, args: list[str], key_extra: list[str]) -> Path:
    """Build ``main`` (one of ``files``: name -> text, written side by side in a scratch
    directory, which is on the include path) with ``args`` (include paths, libraries) and return
    the cached library ``<stem>-<hash>.so``. ``key_extra``: versions the library depends on."""
    flags = ["-O2", "-std=c11", "-fPIC", "-shared", "-ffp-contract=off"]  # no fused multiply-adds:
    # the same rounding as numpy's
    parts = [stem, *flags, *(f"{k}\0{v}" for k, v in sorted(files.items())), *key_extra, sys.platform]
    key = hashlib.sha256("\0".join(parts).encode()).hexdigest()[:16]
    out = cache_dir() / f"{stem}-{key}.so"
    if out.exists():
        return out
    cc = compiler()
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent) as tmp:
        for name, text in files.items():
            (Path(tmp) / name).write_text(text)
        so = Path(tmp) / f"{stem}.so"
        cmd = [cc, *flags, f"-I{tmp}", str(Path(tmp) / main), *args, "-lm", "-o", str(so)]
        res = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if res.returncode != 0:
            raise BuildError(f"{Path(cc).name} failed: {res.stderr.strip()[:400]}")
        os.replace(so, out)  # atomic: another process may be building the same library
    return out


def build_main(what: str, build: Callable[[], Path], errors: tuple[type[Exception], ...], instead: str) -> int:
    """The ``python -m`` entry of a native part: build it and print where, or why not (stderr,
    saying what runs ``instead``); off with ``SAMAVATAR_NATIVE=0``. Always 0: a machine without a
    compiler still runs the reference."""
    if os.environ.get("SAMAVATAR_NATIVE", "1") == "0":
        print(f"{what}: off (SAMAVATAR_NATIVE=0)")
        return 0
    try:
        print(f"{what}: {build()}")
    except errors as exc:
        print(f"{what} unavailable ({exc}): {instead}", file=sys.stderr)
    return 0

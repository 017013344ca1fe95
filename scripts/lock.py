"""The lock (requirements/lock.txt) read as data: what it pins here, and what pyproject.toml asks.

`python scripts/lock.py prune` removes from the running environment every distribution that
the lock does not pin for it (what an older, unlocked setup left behind); scripts/setup.sh
runs it after installing the lock. `python scripts/lock.py check` names every place where the lock
and pyproject.toml disagree (tests/test_lock.py runs it).
"""

from __future__ import annotations

import importlib.metadata as md
import re
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

from packaging.markers import Marker
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]
LOCK = ROOT / "requirements" / "lock.txt"
INSTALLERS = ROOT / "requirements" / "installers.in"
PROJECT = "samavatar"


@dataclass(frozen=True)
class Pin:
    """One locked line: a name, its exact version, the environments it is for, its hashes."""

    name: str
    version: str
    marker: Marker | None
    hashes: tuple[str, ...]
    via: tuple[str, ...]  # who asks for it, as the compiler wrote it ("samavatar (pyproject.toml)", ...)

    def applies(self) -> bool:
        return self.marker is None or self.marker.evaluate()


def read_lock(text: str | None = None) -> list[Pin]:
    """Every pinned entry of the lock, in its order."""
    text = LOCK.read_text() if text is None else text
    pins: list[Pin] = []
    for block in re.split(r"\n(?=[A-Za-z0-9])", text):
        head = block.splitlines()[0].rstrip("\\").strip() if block.strip() else ""
        if not head or head.startswith("#"):
            continue
        req, _, marker = head.partition(";")
        m = re.fullmatch(r"([A-Za-z0-9._-]+)==(\S+)", req.strip())
        if m is None:
            raise ValueError(f"lock line {head!r}: expected NAME==VERSION [; marker]")
        via: list[str] = []
        comments = [c.strip().lstrip("#").strip() for c in block.splitlines() if c.strip().startswith("#")]
        for c in comments:
            if c.startswith("via "):
                via.append(c[4:].strip())
            elif c and c != "via":
                via.append(c)
        pins.append(
            Pin(
                name=canonicalize_name(m.group(1)),
                version=m.group(2),
                marker=Marker(marker.strip()) if marker.strip() else None,
                hashes=tuple(re.findall(r"--hash=(sha256:[0-9a-f]{64})", block)),
                via=tuple(via),
            )
        )
    return pins


def direct_requirements(pyproject: str | None = None, installers: str | None = None) -> list[Requirement]:
    """What pyproject.toml asks for (runtime, every extra and the build backend; the project's own
    extras left out) and what requirements/installers.in adds."""
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text() if pyproject is None else pyproject)
    lines = list(meta["project"]["dependencies"]) + list(meta.get("build-system", {}).get("requires", []))
    for extra in meta["project"].get("optional-dependencies", {}).values():
        lines += extra
    text = INSTALLERS.read_text() if installers is None else installers
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            lines.append(line)
    reqs = [Requirement(s) for s in lines]
    return [r for r in reqs if canonicalize_name(r.name) != PROJECT]


def disagreements(pyproject: str | None = None, lock: str | None = None, installers: str | None = None) -> list[str]:
    """Where the lock and pyproject.toml (with installers.in) part: a requirement the lock does not
    pin, a pin outside its requirement's range, a pin without hashes, or a package the lock still
    lists as the project's own that pyproject.toml no longer asks for. Empty when they agree."""
    pins = read_lock(lock)
    by_name: dict[str, list[Pin]] = {}
    for pin in pins:
        by_name.setdefault(pin.name, []).append(pin)
    out: list[str] = []
    direct = direct_requirements(pyproject, installers)
    for req in direct:
        name = canonicalize_name(req.name)
        if name not in by_name:
            out.append(f"{req}: not in the lock")
            continue
        for pin in by_name[name]:
            if not req.specifier.contains(pin.version, prereleases=True):
                where = f" ({pin.marker})" if pin.marker is not None else ""
                out.append(f"{req}: the lock pins {pin.name}=={pin.version}{where}, outside the range")
    asked = {canonicalize_name(r.name) for r in direct}
    for pin in pins:
        if not pin.hashes:
            out.append(f"{pin.name}=={pin.version}: no hashes")
        if any(v.startswith(f"{PROJECT} (pyproject.toml)") for v in pin.via) and pin.name not in asked:
            out.append(f"{pin.name}: the lock has it for pyproject.toml, which no longer asks for it")
    return out


def prune() -> list[str]:
    """Uninstall what the lock does not pin for this environment; returns the names removed."""
    keep = {p.name for p in read_lock() if p.applies()} | {PROJECT}
    have = {canonicalize_name(d.metadata["Name"]) for d in md.distributions() if d.metadata["Name"]}
    extra = sorted(have - keep)
    if extra:
        subprocess.run([sys.executable, "-m", "pip", "uninstall", "--quiet", "--yes", *extra], check=True)
    return extra


if __name__ == "__main__":
    if sys.argv[1:] == ["prune"]:
        removed = prune()
        if removed:
            print("setup: removed what the lock does not list:", " ".join(removed))
    elif sys.argv[1:] == ["check"]:
        problems = disagreements()
        for p in problems:
            print("lock:", p, file=sys.stderr)
        if problems:
            sys.exit("the lock and pyproject.toml disagree: run scripts/update-lock.sh --no-upgrade")
    else:
        sys.exit("usage: python scripts/lock.py prune|check")

"""The lock (requirements/lock.txt) against pyproject.toml and against what is installed: a change
of either that the other does not follow fails here, and so does an environment off the lock."""

from __future__ import annotations

import importlib.metadata as md
import importlib.util
import re
import sys
from pathlib import Path
from types import ModuleType

from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]


def _lock_tools() -> ModuleType:
    spec = importlib.util.spec_from_file_location("lock_tools", ROOT / "scripts" / "lock.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["lock_tools"] = mod
    spec.loader.exec_module(mod)
    return mod


lock = _lock_tools()
PYPROJECT = (ROOT / "pyproject.toml").read_text()
LOCK = lock.LOCK.read_text()


def test_the_lock_and_pyproject_agree() -> None:
    assert lock.disagreements() == []
    pins = lock.read_lock()
    assert len(pins) > 50 and all(p.hashes for p in pins)  # the whole tree, every line hashed
    names = {p.name for p in pins}
    assert {"numpy", "mujoco", "pytest", "eclipse-zenoh", "ray", "setuptools", "pip", "uv"} <= names


def test_a_range_that_excludes_the_locked_version_is_caught() -> None:
    numpy = next(p for p in lock.read_lock() if p.name == "numpy" and p.applies())
    major = int(numpy.version.split(".")[0])
    just_outside = PYPROJECT.replace('"numpy>=1.26,<3"', f'"numpy>=1.26,<{numpy.version}"')
    just_inside = PYPROJECT.replace('"numpy>=1.26,<3"', f'"numpy>={numpy.version},<{major + 1}"')
    assert just_outside != PYPROJECT and just_inside != PYPROJECT
    out = lock.disagreements(pyproject=just_outside)  # this Python's pin and any newer one for newer Pythons
    assert out and all(o.startswith(f"numpy<{numpy.version},>=1.26: the lock pins numpy==") for o in out)
    assert any(f"numpy=={numpy.version}" in o and "outside the range" in o for o in out)
    assert lock.disagreements(pyproject=just_inside) == []


def test_a_new_or_a_dropped_dependency_is_caught() -> None:
    added = PYPROJECT.replace('    "numpy>=1.26,<3",\n', '    "numpy>=1.26,<3",\n    "tqdm>=4",\n')
    assert lock.disagreements(pyproject=added) == ["tqdm>=4: not in the lock"]
    dropped = PYPROJECT.replace('    "pillow>=10,<13",\n', "")
    assert dropped != PYPROJECT
    out = lock.disagreements(pyproject=dropped)
    assert out == ["pillow: the lock has it for pyproject.toml, which no longer asks for it"]
    # an installer the lock carries is a requirement like any other
    assert lock.disagreements(installers="pip>=24\nsetuptools>=77\nwheel>=0.40\n") == ["wheel>=0.40: not in the lock"]


def test_a_lock_line_without_hashes_is_caught() -> None:
    first = re.search(r"^(\S+)==(\S+) \\\n(    --hash=\S+(?: \\)?\n)+", LOCK, flags=re.M)
    assert first is not None
    name = first.group(1)
    bare = LOCK.replace(first.group(0), f"{first.group(1)}=={first.group(2)}\n", 1)
    out = lock.disagreements(lock=bare)
    assert out == [f"{canonicalize_name(name)}=={first.group(2)}: no hashes"]


def test_what_is_installed_is_the_lock() -> None:
    """scripts/setup.sh installed exactly the lock: every package it pins for this Python at its
    version, and nothing else but the project."""
    want = {p.name: p.version for p in lock.read_lock() if p.applies()}
    have = {canonicalize_name(d.metadata["Name"]): d.version for d in md.distributions() if d.metadata["Name"]}
    assert have.pop("samavatar") == md.version("samavatar")
    assert have == want

"""The house's layers as a checked contract: ``lint-imports`` (the contracts in pyproject.toml)
passes here and fails on a copy of the package with an upward import or a circle added; every
module says what it is for; no source file outgrows 700 lines; the onboard code imports numpy,
scipy, the standard library and the model only."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "samavatar"
LINT = Path(sys.executable).with_name("lint-imports")
MODEL = {"params", "geometry", "kinematics", "tendons", "mass", "dynamics", "compensation", "interfaces", "cbuild"}


def _lint(src_root: Path | None = None) -> subprocess.CompletedProcess[str]:
    """lint-imports with the project's contracts, on the installed package or on a copy."""
    env = {**os.environ}
    if src_root is not None:  # the copy comes first on the path: grimp reads it, not the checkout
        env["PYTHONPATH"] = str(src_root)
    return subprocess.run(
        [str(LINT), "--no-cache", "--no-logo", str(ROOT / "pyproject.toml")],
        cwd=ROOT, capture_output=True, text=True, timeout=120, env=env,
    )  # fmt: skip


def _copy_with(tmp_path: Path, module: str, line: str) -> Path:
    """A copy of the package whose ``module`` (a path under samavatar/) also has ``line``."""
    dst = tmp_path / "src"
    shutil.copytree(SRC, dst / "samavatar", ignore=shutil.ignore_patterns("__pycache__", "*.so"))
    f = dst / "samavatar" / module
    f.write_text(f.read_text() + f"\n{line}\n")
    return dst


def test_the_contracts_hold() -> None:
    out = _lint()
    assert out.returncode == 0, out.stdout + out.stderr
    assert "Contracts: 3 kept, 0 broken." in out.stdout


def test_an_unchanged_copy_passes() -> None:
    """The copy below is what lint-imports reads (else the failures that follow prove nothing)."""
    assert _lint(SRC.parent).returncode == 0


@pytest.mark.parametrize(
    ("module", "line", "contract", "names"),
    [
        # the onboard code reaching up into the simulator: a layer and the onboard wall
        ("control/hand.py", "import samavatar.sim.simulator", "the layers", "samavatar.control.hand -> samavatar.sim"),
        # the model reaching up into the recorder
        ("params/base.py", "import samavatar.record.log", "the layers", "samavatar.params.base -> samavatar.record"),
        # two siblings of one layer: the simulated world and the onboard code are independent
        (
            "sim/faults.py",
            "import samavatar.control.supervisor",
            "the layers",
            "samavatar.sim.faults -> samavatar.control",
        ),
        # a circle inside one package
        ("sim/sensors.py", "import samavatar.sim.simulator", "no import circles", ".sensors"),
    ],
)
def test_an_upward_import_or_a_circle_breaks_a_contract(
    tmp_path: Path, module: str, line: str, contract: str, names: str
) -> None:
    out = _lint(_copy_with(tmp_path, module, line))
    assert out.returncode == 1, out.stdout
    broken = out.stdout.split("Broken contracts", 1)[1]
    assert contract in broken and names in broken, broken


def test_the_onboard_code_imports_numpy_scipy_and_the_model_only() -> None:
    graph = grimp.build_graph("samavatar", include_external_packages=True)
    seen: set[str] = set()
    for m in graph.find_descendants("samavatar.control") | {"samavatar.control"}:
        for i in graph.find_modules_directly_imported_by(m):
            top = i.split(".")[0]
            if top == "samavatar":
                part = i.split(".")[1]
                assert part == "control" or part in MODEL, f"{m} imports {i}"
            elif top not in sys.stdlib_module_names:
                seen.add(top)
    assert seen == {"numpy", "scipy"}


def test_every_module_says_what_it_is_for_and_none_outgrows_700_lines() -> None:
    files = sorted(SRC.rglob("*.py"))
    assert len(files) > 60
    for f in files:
        text = f.read_text()
        doc = ast.get_docstring(ast.parse(text))
        assert doc and len(doc.split()) >= 5, f"{f.relative_to(ROOT)} has no docstring saying what it is for"
        assert text.count("\n") <= 700, f"{f.relative_to(ROOT)} has {text.count(chr(10))} lines"
    for f in sorted((ROOT / "tests").glob("*.py")) + sorted((ROOT / "benchmarks").glob("*.py")):
        assert f.read_text().count("\n") <= 700, f"{f.relative_to(ROOT)} has grown past 700 lines"

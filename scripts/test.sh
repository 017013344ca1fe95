#!/usr/bin/env bash
# Quick start, command 2: set everything up, then lint, type-check, check the layers and run the tests.
# Extra arguments go to pytest, e.g. `bash scripts/test.sh -k kinematics`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
echo "== ruff"
.venv/bin/ruff check .
.venv/bin/ruff format --check .
echo "== mypy"
.venv/bin/mypy
echo "== lint-imports (the layers, pyproject.toml)"
.venv/bin/lint-imports --no-logo
echo "== pytest"
exec .venv/bin/pytest "$@"

#!/usr/bin/env bash
# Quick start, command 2: set everything up, then lint, type-check and run the tests.
# Extra arguments go to pytest, e.g. `bash scripts/test.sh -k kinematics`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
echo "== ruff"
.venv/bin/ruff check .
.venv/bin/ruff format --check .
echo "== mypy"
.venv/bin/mypy
echo "== pytest"
exec .venv/bin/pytest "$@"

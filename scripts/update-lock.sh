#!/usr/bin/env bash
# Refresh the lock (requirements/lock.txt) to today's releases within pyproject.toml's ranges,
# then install exactly it and run the whole suite: updating is one deliberate, tested step.
# Commit the new lock only if the suite passes. Extra arguments go to `uv pip compile`
# (e.g. `--upgrade-package mujoco` to move one package, `--no-upgrade` to re-lock a change of
# pyproject.toml with the least movement).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null  # .venv with the current lock, and uv (a dev dependency) in it
upgrade=(--upgrade)
for a in "$@"; do case "$a" in --no-upgrade|--upgrade-package*|-P) upgrade=() ;; esac; done
args=()
for a in "$@"; do [ "$a" = "--no-upgrade" ] || args+=("$a"); done
echo "== uv pip compile"
UV_PYTHON_DOWNLOADS=never .venv/bin/uv pip compile pyproject.toml requirements/installers.in \
    --all-extras --universal --generate-hashes --python-version 3.11 \
    --custom-compile-command "bash scripts/update-lock.sh" \
    "${upgrade[@]}" "${args[@]}" -o requirements/lock.txt >/dev/null  # (it prints the lock too)
git --no-pager diff --stat -- requirements/lock.txt || true
echo "== the suite on the new lock"
exec bash scripts/test.sh

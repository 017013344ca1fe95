#!/usr/bin/env bash
# Quick start, command 1: set everything up and run the main job.
# Extra arguments go to the main job, e.g. `bash scripts/run.sh --json`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/samavatar validate "$@"

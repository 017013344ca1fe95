#!/usr/bin/env bash
# Create (or update) the project's virtual environment in .venv with samavatar and its
# test tools installed, and the system library for offscreen rendering. Safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-python3}"

# OSMesa lets MuJoCo render camera images without a GPU or display (Debian: libosmesa6)
if ! ldconfig -p 2>/dev/null | grep -q libOSMesa; then
    if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
        echo "setup: installing libosmesa6 (offscreen rendering)"
        DEBIAN_FRONTEND=noninteractive apt-get install -y -q libosmesa6 >/dev/null 2>&1 || {
            apt-get update -q >/dev/null
            DEBIAN_FRONTEND=noninteractive apt-get install -y -q libosmesa6 >/dev/null
        }
    else
        echo "setup: warning: libOSMesa not found; camera rendering needs it (apt-get install libosmesa6)" >&2
    fi
fi

if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip >/dev/null 2>&1 || true
.venv/bin/python -m pip install --quiet -e '.[dev]' 2>&1 | grep -v "is ignored: it is neither a file nor a directory" || true
.venv/bin/python -c "import samavatar, mujoco" # fails loudly if the install did not take

#!/usr/bin/env bash
# Create (or update) the project's virtual environment in .venv with samavatar and its
# test tools installed, and the system library for offscreen rendering. Safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-python3}"

# System packages: OSMesa lets MuJoCo render camera images without a GPU or display;
# Chromium runs the operator page in the browser tests; a C compiler builds the simulator's
# inner loops (samavatar.sim.native; without one the Python reference runs, slower)
# (Debian: libosmesa6, chromium, gcc).
need=()
ldconfig -p 2>/dev/null | grep -q libOSMesa || need+=(libosmesa6)
command -v chromium >/dev/null || need+=(chromium)
command -v cc >/dev/null || command -v gcc >/dev/null || need+=(gcc libc6-dev)
if [ ${#need[@]} -gt 0 ]; then
    if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
        echo "setup: installing ${need[*]}"
        DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${need[@]}" >/dev/null 2>&1 || {
            apt-get update -q >/dev/null
            DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${need[@]}" >/dev/null
        }
    else
        echo "setup: warning: missing ${need[*]} (apt-get install ${need[*]}): rendering, browser tests and the native inner loops need them" >&2
    fi
fi

# IWER (npm) emulates a WebXR headset in the browser tests; test-only, never served to users
if command -v npm >/dev/null && [ ! -f tests/browser/node_modules/iwer/build/iwer.min.js ]; then
    npm ci --prefix tests/browser --no-audit --no-fund --silent >/dev/null 2>&1 || \
        echo "setup: warning: npm could not install IWER for the WebXR browser test" >&2
fi

if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
fi
# Exactly the lock (requirements/lock.txt: every package pinned, with its hashes; refreshed
# by scripts/update-lock.sh), then the project itself on top of it, editable, resolving nothing.
pip_quiet() {
    local out
    if ! out=$(.venv/bin/python -m pip "$@" 2>&1); then
        echo "$out" | grep -v "is ignored: it is neither a file nor a directory" >&2
        return 1
    fi
    echo "$out" | grep -v "is ignored: it is neither a file nor a directory" || true
}
pip_quiet install --quiet --require-hashes --no-deps -r requirements/lock.txt
.venv/bin/python scripts/lock.py prune  # what the lock does not list (an older setup's leftovers)
pip_quiet install --quiet --no-deps --no-build-isolation -e .
pip_quiet check >/dev/null
.venv/bin/python -c "import samavatar, mujoco" # fails loudly if the install did not take
.venv/bin/python -m samavatar.sim.native  # builds the native inner loops once, or says why it cannot
.venv/bin/python -m samavatar.control.native  # the onboard stack's numerics in C, likewise

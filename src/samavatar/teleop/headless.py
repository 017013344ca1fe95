"""Debian's Chromium, headless, on a machine with no network but loopback: for the operator
page's browser tests and the link benchmark (Playwright drives it; nothing is downloaded).

Without the background-networking flags Chromium keeps trying to reach Google's hosts and
its connections are refused, many at a time; ``--no-sandbox`` because CI runs as root.
"""

from __future__ import annotations

import shutil

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
HEADLESS_ARGS = (
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)
WEBGL_ARGS = ("--use-gl=swiftshader", "--enable-unsafe-swiftshader")  # WebGL on the CPU (the headset view)

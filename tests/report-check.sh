#!/usr/bin/env bash
# `make report-check`: results/report/index.html (make reproduce) rendered in headless
# Chromium; fails on an image that did not load, a console or page error, a failed request
# or an empty table, or a page wider than a phone's 390 px, and saves
# results/report/screenshot.png (full page) and screenshot-phone.png for a person to look at.
# Installs Debian's chromium and playwright-core (npm, into ~/.cache) when missing.
set -euo pipefail
page=$PWD/results/report/index.html
if [ ! -f "$page" ]; then
    echo "report-check: $page missing (run make reproduce first)" >&2
    exit 2
fi
SUDO=$([ "$(id -u)" = 0 ] || echo sudo)
command -v chromium >/dev/null || $SUDO apt-get install -y chromium || { $SUDO apt-get update && $SUDO apt-get install -y chromium; }
export PLAYWRIGHT_DIR=${PLAYWRIGHT_DIR:-$HOME/.cache/reachgrasp-report-check}
if [ ! -d "$PLAYWRIGHT_DIR/node_modules/playwright-core" ]; then
    mkdir -p "$PLAYWRIGHT_DIR"
    (cd "$PLAYWRIGHT_DIR" && { [ -f package.json ] || npm init -y >/dev/null; } && npm install playwright-core@1 --no-audit --no-fund >/dev/null)
fi
timeout 300 node tests/report-check.mjs "$page" "$PWD/results/report/screenshot.png"

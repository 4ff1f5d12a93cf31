#!/usr/bin/env bash
# `make report-check`: results/report/index.html (make reproduce) rendered in headless
# Chromium; fails on an image that did not load, a console or page error, a failed request
# or an empty table, or a page wider than a phone's 390 px, and saves
# results/report/screenshot.png (full page) and screenshot-phone.png for a person to look at.
# Then the trial viewers of the report and of a `reachgrasp view` page: drawn, the time
# slider and the trial picker change the picture, a phone's width works (screenshots
# results/report/viewer-*.png), the report under 25 MB and a one-trial page under 3 MB.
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
# A page of `reachgrasp view` (the home environment's chosen trials), and one of one trial
# for the size limit; three.js is installed into ~/.cache by the first.
BIN=${BIN:-${CARGO_TARGET_DIR:-$PWD/target}/release/reachgrasp}
view=$PWD/results/report/view-home-env.html
one=$PWD/results/report/view-one-trial.html
"$BIN" view results/home-env/runs.parquet --out "$view"
"$BIN" view results/home-env/runs.parquet --json --out "$PWD/results/report/view-home-env.json" >/dev/null
key=$(node -e 'console.log(JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"))[0].key)' "$PWD/results/report/view-home-env.json")
"$BIN" view results/home-env/runs.parquet --trial "$key" --out "$one"
timeout 600 node tests/report-check.mjs "$page" "$PWD/results/report/screenshot.png" "$view" "$one"

#!/usr/bin/env bash
# `make ompl-log-check`: every study's runs.parquet exported as an OMPL benchmark log loads
# with OMPL's own reader (ompl_benchmark_statistics, Debian's ompl-demos) into a database
# with one run per row of our results. Needs the studies' results (make smoothing-study
# apple-harvest home-env); installs ompl-demos when missing.
set -euo pipefail
BIN=${BIN:-${CARGO_TARGET_DIR:-$PWD/target}/release/reachgrasp}
if ! command -v ompl_benchmark_statistics >/dev/null; then
    SUDO=$([ "$(id -u)" = 0 ] || echo sudo)
    $SUDO apt-get install -y ompl-demos || { $SUDO apt-get update && $SUDO apt-get install -y ompl-demos; }
fi
out=results/ompl-logs
mkdir -p "$out"
status=0
for study in smoothing-study apple-harvest home-env; do
    runs=results/$study/runs.parquet
    if [ ! -f "$runs" ]; then
        echo "ompl-log-check: $runs missing (run make $study first)" >&2
        exit 2
    fi
    rows=$("$BIN" export ompl-log "$runs" --out "$out/$study.log" | sed -n 's/^wrote \([0-9]*\) runs.*/\1/p')
    rm -f "$out/$study.db"
    ompl_benchmark_statistics "$out/$study.log" -d "$out/$study.db" >/dev/null
    loaded=$(python3 -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); print(c.execute('select count(*) from runs').fetchone()[0])" "$out/$study.db")
    planners=$(python3 -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); print(', '.join(r[0] for r in c.execute('select name from plannerConfigs order by id')))" "$out/$study.db")
    if [ "$rows" = "$loaded" ] && [ -n "$rows" ]; then
        echo "ompl-log-check: $study: $loaded of $rows rows loaded by ompl_benchmark_statistics ($planners)"
    else
        echo "ompl-log-check: $study: the database holds $loaded runs, the table $rows rows" >&2
        status=1
    fi
done
# The anytime study's progress samples (when it has been run: make beyond-anytime) load into
# the database's progress table.
if [ -f results/beyond-anytime/progress.parquet ]; then
    "$BIN" export ompl-log results/beyond-anytime/runs.parquet --out "$out/beyond-anytime.log" >/dev/null
    rm -f "$out/beyond-anytime.db"
    ompl_benchmark_statistics "$out/beyond-anytime.log" -d "$out/beyond-anytime.db" >/dev/null
    loaded=$(python3 -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); print(c.execute('select count(*) from progress').fetchone()[0])" "$out/beyond-anytime.db")
    echo "ompl-log-check: beyond-anytime: $loaded progress samples loaded by ompl_benchmark_statistics"
    if [ "$loaded" -eq 0 ]; then
        echo "ompl-log-check: beyond-anytime: no progress samples loaded" >&2
        status=1
    fi
fi
exit $status

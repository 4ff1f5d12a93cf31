#!/usr/bin/env bash
# Cost as designs grow: home-env at its own 100 repetitions (2,400 plans) and at
# SCALE times that, each run timed and its peak memory read by /usr/bin/time; the larger one
# also as two shards merged. Prints, and writes to results/bench/scale/report.md: plans per
# second, the time factor, peak RSS, the output size per 1,000 plans, and the share of the
# run spent writing results after the sweep and merging shards.
#
#   benches/scale.sh [BIN] [SCALE]     (make bench-scale: the release binary, SCALE 10)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${1:-${CARGO_TARGET_DIR:-$PWD/target}/release/reachgrasp}
SCALE=${2:-10}
OUT=results/bench/scale
mkdir -p "$OUT"
[ -x /usr/bin/time ] || { echo "bench-scale: needs /usr/bin/time (apt-get install time)" >&2; exit 2; }
# Grasp models first, so that learning is not timed.
"$BIN" learn mug >/dev/null
"$BIN" learn pan >/dev/null

# run REPS DIR [SHARD]: one timed run; prints "wall_s peak_kib sweep_s write_s".
run() {
  local reps=$1 dir=$2 shard=${3:-}
  rm -rf "$dir"
  /usr/bin/time -f "%e %M" -o "$dir.time" "$BIN" run experiments/home-env.toml --quiet --repetitions "$reps" --out "$dir" ${shard:+--shard "$shard"} >"$dir.log" 2>&1
  local sweep write
  sweep=$(sed -n 's/.* in \([0-9.]*\) s (\([0-9]*\) plans; results written in \([0-9.]*\) s.*/\1/p' "$dir.log")
  write=$(sed -n 's/.* in \([0-9.]*\) s (\([0-9]*\) plans; results written in \([0-9.]*\) s.*/\3/p' "$dir.log")
  echo "$(cat "$dir.time") ${sweep:-nan} ${write:-nan}"
}

size_kib() { du -sk "$1"/runs.parquet "$1"/paths.parquet | awk '{s += $1} END {print s}'; }

base=$(run 100 "$OUT/x1")
big=$(run $((100 * SCALE)) "$OUT/x$SCALE")
run $((100 * SCALE)) "$OUT/x$SCALE-shard1" 1/2 >/dev/null
run $((100 * SCALE)) "$OUT/x$SCALE-shard2" 2/2 >/dev/null
rm -rf "$OUT/x$SCALE-merged"
/usr/bin/time -f "%e" -o "$OUT/merge.time" "$BIN" merge "$OUT/x$SCALE-shard1" "$OUT/x$SCALE-shard2" --out "$OUT/x$SCALE-merged" >"$OUT/merge.log" 2>&1
merge_s=$(cat "$OUT/merge.time")
"$BIN" compare "$OUT/x$SCALE/runs.parquet" "$OUT/x$SCALE-merged/runs.parquet" >/dev/null || { echo "bench-scale: the merged shards differ from the whole run" >&2; exit 1; }

python3 - "$SCALE" "$base" "$big" "$merge_s" "$(size_kib "$OUT/x1")" "$(size_kib "$OUT/x$SCALE")" "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)" <<'EOF' | tee "$OUT/report.md"
import sys
scale = int(sys.argv[1])
(w1, m1, s1, r1), (w2, m2, s2, r2) = ([float(v) for v in a.split()] for a in sys.argv[2:4])
merge = float(sys.argv[4])
k1, k2 = float(sys.argv[5]), float(sys.argv[6])
n1, n2 = 2400, 2400 * scale
print(f"home-env at 1x and {scale}x its repetitions, {sys.argv[7]}, {n2} plans at the larger size\n")
print("| plans | wall s | sweep s | plans/s (sweep) | peak RSS MiB | output KiB per 1,000 plans | results written after the sweep, s (share of the sweep) |")
print("|---|---|---|---|---|---|---|")
for n, w, m, s, r, k in [(n1, w1, m1, s1, r1, k1), (n2, w2, m2, s2, r2, k2)]:
    print(f"| {n} | {w:.1f} | {s:.1f} | {n / s:.0f} | {m / 1024:.0f} | {k / n * 1000:.0f} | {r:.2f} ({100 * r / s:.1f} %) |")
print(f"\ntime factor for {scale}x the plans: wall {w2 / w1:.2f}x, sweep {s2 / s1:.2f}x; peak memory {m2 / m1:.2f}x")
print(f"merging the {scale}x run's two shards: {merge:.2f} s ({100 * merge / s2:.1f} % of the whole run's sweep); merged rows equal the whole run's")
EOF

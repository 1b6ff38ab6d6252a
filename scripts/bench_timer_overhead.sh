#!/usr/bin/env bash
# What the phase timers cost: CONFIG trained with runtime.phase_timers on and off,
# interleaved over --repeats rounds (stop-on-target off), median env steps/s of each and
# their ratio, and the median of the rounds' own on/off ratios (each round's two runs back to
# back, the order alternating).
#
#   scripts/bench_timer_overhead.sh [CONFIG] [--threads 2] [--seconds 10] [--repeats 5] [--out DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
config=configs/cartpole_a3c.yaml
if [ $# -gt 0 ] && [[ "$1" != --* ]]; then config=$1; shift; fi
threads=2; seconds=10; repeats=5; out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --threads) threads=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --repeats) repeats=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "$0: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -f "$config" ] || { echo "$0: cannot read config '$config'" >&2; exit 2; }
[ -x build/asyncrl ] || ./scripts/build.sh
out=${out:-out/bench_timer_overhead/$(basename "$config" .yaml)-$(date -u +%Y%m%d-%H%M%S)}
mkdir -p "$out"
for ((r = 0; r < repeats; r++)); do
  # the order alternates between rounds, so that neither mode always runs first
  modes="true false"; [ $((r % 2)) -eq 1 ] && modes="false true"
  for mode in $modes; do
    ./build/asyncrl train "$config" --threads "$threads" --max-seconds "$seconds" --max-steps 0 --seed "$r" \
      --set runtime.stop_on_target=false --set runtime.phase_timers=$mode --set checkpoint.every_seconds=0 \
      --run-dir "$out/timers-$mode-r$r" --quiet >"$out/timers-$mode-r$r.log" 2>&1
  done
done
python3 - "$out" "$repeats" "$config" "$threads" "$seconds" <<'PY'
import json, os, statistics, sys
out, repeats, config, threads, seconds = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5]
rate = {m: [json.load(open(os.path.join(out, f"timers-{m}-r{r}", "summary.json")))["steps_per_s"] for r in range(repeats)]
        for m in ("true", "false")}
on, off = statistics.median(rate["true"]), statistics.median(rate["false"])
print(f"{config}, {threads} threads, {seconds} s per run, {repeats} interleaved rounds")
print(f"timers on : {on:12.0f} steps/s (median)   runs: " + " ".join(f"{x / 1e6:.3f}M" for x in rate["true"]))
print(f"timers off: {off:12.0f} steps/s (median)   runs: " + " ".join(f"{x / 1e6:.3f}M" for x in rate["false"]))
print(f"overhead: {100.0 * (1.0 - on / off):+.2f}% of throughput (ratio of the medians)")
# each round's on/off pair ran back to back: its ratio is the least exposed to the host's drift
pairs = sorted(1.0 - a / b for a, b in zip(rate["true"], rate["false"]))
print(f"per round: median {100.0 * statistics.median(pairs):+.2f}%, rounds " + " ".join(f"{100 * x:+.1f}%" for x in pairs))
PY

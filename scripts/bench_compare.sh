#!/usr/bin/env bash
# Throughput of two asyncrl binaries (before / after a change) on one config, interleaved:
# each round runs binary A at every thread count, then binary B, so the shared machine's
# passing load hits both alike; each figure is the median over the rounds.
#
#   scripts/bench_compare.sh BIN_A BIN_B [--config C] [--threads 1,2,16] [--seconds 10] [--repeats 3] [--out DIR]
#
# Example (the tree before a change, built in a worktree):
#   git worktree add /tmp/before HEAD~1 && (cd /tmp/before && ./scripts/build.sh)
#   scripts/bench_compare.sh /tmp/before/build/asyncrl build/asyncrl
set -euo pipefail
cd "$(dirname "$0")/.."
usage="usage: $0 BIN_A BIN_B [--config C] [--threads 1,2,16] [--seconds 10] [--repeats 3] [--out DIR]"
[ $# -ge 2 ] || { echo "$usage" >&2; exit 2; }
bin_a=$1; bin_b=$2; shift 2
config=configs/cartpole_a3c.yaml; threads=1,2,16; seconds=10; repeats=3; out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --config) config=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --repeats) repeats=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "$0: unknown argument '$1'" >&2; echo "$usage" >&2; exit 2 ;;
  esac
done
for b in "$bin_a" "$bin_b"; do
  [ -x "$b" ] || { echo "$0: '$b' is not an executable" >&2; exit 2; }
done
[ -f "$config" ] || { echo "$0: cannot read config '$config'" >&2; exit 2; }
out=${out:-out/bench_compare/$(basename "$config" .yaml)-$(date -u +%Y%m%d-%H%M%S)}
mkdir -p "$out"
IFS=, read -ra counts <<<"$threads"
for ((r = 0; r < repeats; r++)); do
  for side in a b; do
    bin=$bin_a; [ "$side" = b ] && bin=$bin_b
    for n in "${counts[@]}"; do
      "$bin" train "$config" --threads "$n" --max-seconds "$seconds" --max-steps 0 --seed "$r" \
        --set runtime.stop_on_target=false --run-dir "$out/$side-threads$n-r$r" --quiet >"$out/$side-threads$n-r$r.log" 2>&1
    done
  done
done
python3 - "$out" "$threads" "$repeats" "$bin_a" "$bin_b" "$config" "$seconds" <<'PY'
import json, statistics, sys
out, threads, repeats, bin_a, bin_b, config, seconds = sys.argv[1:8]
threads, repeats = threads.split(","), int(repeats)
print(f"{config}, {seconds} s per run, {repeats} interleaved rounds; A = {bin_a}, B = {bin_b}")
print(f"{'threads':>7} {'A steps/s':>12} {'B steps/s':>12} {'B / A':>7}   A runs | B runs")
med = {}
for n in threads:
    runs = {s: [json.load(open(f"{out}/{s}-threads{n}-r{r}/summary.json"))["steps_per_s"] for r in range(repeats)]
            for s in "ab"}
    med["a", n], med["b", n] = statistics.median(runs["a"]), statistics.median(runs["b"])
    each = lambda v: " ".join(f"{x / 1e6:.2f}M" for x in v)
    print(f"{n:>7} {med['a', n]:12.0f} {med['b', n]:12.0f} {med['b', n] / med['a', n]:6.3f}x   {each(runs['a'])} | {each(runs['b'])}")
if len(threads) > 1:
    base = threads[0]
    for s, name in (("a", "A"), ("b", "B")):
        print(f"{name}: " + ", ".join(f"{n} threads {med[s, n] / med[s, base]:.2f}x" for n in threads[1:]) + f" the {base}-thread rate")
PY

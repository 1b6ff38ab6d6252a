#!/usr/bin/env bash
# Throughput benchmark: env steps/s of CONFIG for several thread counts, each a fresh run
# of S seconds with the target stop disabled, and the ratio to 1 thread from the same run.
#
#   scripts/bench_throughput.sh CONFIG [--threads 1,2,16] [--seconds 20] [--out DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 1 ]; then
  echo "usage: $0 CONFIG [--threads 1,2,16] [--seconds 20] [--out DIR]" >&2
  exit 2
fi
config=$1; shift
threads=1,2,16; seconds=20; out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --threads) threads=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "$0: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -f "$config" ] || { echo "$0: cannot read config '$config'" >&2; exit 2; }
[ -x build/asyncrl ] || ./scripts/build.sh
name=$(basename "$config" .yaml)
out=${out:-out/bench_throughput/$name-$(date -u +%Y%m%d-%H%M%S)}
mkdir -p "$out"
IFS=, read -ra counts <<<"$threads"
for n in "${counts[@]}"; do
  ./build/asyncrl train "$config" --threads "$n" --max-seconds "$seconds" --max-steps 0 \
    --set runtime.stop_on_target=false --run-dir "$out/threads$n" --quiet >"$out/threads$n.log" 2>&1
done
python3 - "$out" "$threads" "$config" "$seconds" <<'PY'
import json, os, sys
out, threads, config, seconds = sys.argv[1], [int(t) for t in sys.argv[2].split(",")], sys.argv[3], sys.argv[4]
base = None
print(f"{config}, {seconds} s per run, {os.cpu_count()} cores")
print(f"{'threads':>7} {'steps/s':>10} {'vs 1 thread':>11}")
for n in threads:
    j = json.load(open(os.path.join(out, f"threads{n}", "summary.json")))
    sps = j["steps_per_s"]
    if n == threads[0]:
        base = sps
    print(f"{n:>7} {sps:10.0f} {sps / base:10.2f}x")
PY

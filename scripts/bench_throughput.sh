#!/usr/bin/env bash
# Throughput benchmark: env steps/s of CONFIG for several thread counts, each a fresh run
# of S seconds with the target stop disabled, and the ratio to 1 thread from the same run.
#
#   scripts/bench_throughput.sh CONFIG [--threads 1,2,16] [--seconds 20] [--repeats 3] [--out DIR]
#
# The thread counts run interleaved, --repeats rounds of them, and each count's figure is the
# median over its rounds: a shared machine's passing load then hits every count alike.
# Each round also measures the machine's own ceiling: as many independent 1-thread
# processes as there are cores, at once; their summed steps/s against the 1-thread run is
# the most any runtime could scale to at that moment (nothing is shared between them).
# And each round runs 1 thread pinned to each core in turn (taskset): on a machine whose
# cores differ in speed (this shared VM's do, by 1.3-1.5x) an unpinned 1-thread run
# measures whichever core it landed on, so the script also reports the ratios against the
# mean of the cores' 1-thread rates, the baseline that an n-core run's ideal is n times of.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 1 ]; then
  echo "usage: $0 CONFIG [--threads 1,2,16] [--seconds 20] [--repeats 3] [--out DIR]" >&2
  exit 2
fi
config=$1; shift
threads=1,2,16; seconds=20; repeats=3; out=""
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
name=$(basename "$config" .yaml)
out=${out:-out/bench_throughput/$name-$(date -u +%Y%m%d-%H%M%S)}
mkdir -p "$out"
IFS=, read -ra counts <<<"$threads"
ncores=$(nproc)
# the cores this process may use, in order (nproc counts the same set)
mapfile -t cores < <(python3 -c 'import os; print("\n".join(str(c) for c in sorted(os.sched_getaffinity(0))))')
for ((r = 0; r < repeats; r++)); do
  for n in "${counts[@]}"; do
    ./build/asyncrl train "$config" --threads "$n" --max-seconds "$seconds" --max-steps 0 --seed "$r" \
      --set runtime.stop_on_target=false --run-dir "$out/threads$n-r$r" --quiet >"$out/threads$n-r$r.log" 2>&1
  done
  for ((p = 0; p < ncores; p++)); do
    taskset -c "${cores[p]}" ./build/asyncrl train "$config" --threads 1 --max-seconds "$seconds" --max-steps 0 \
      --seed "$r" --set runtime.stop_on_target=false --run-dir "$out/core$p-r$r" --quiet >"$out/core$p-r$r.log" 2>&1
  done
  for ((p = 0; p < ncores; p++)); do
    ./build/asyncrl train "$config" --threads 1 --max-seconds "$seconds" --max-steps 0 --seed "$r" \
      --set runtime.stop_on_target=false --run-dir "$out/ceiling-r$r-p$p" --quiet >"$out/ceiling-r$r-p$p.log" 2>&1 &
  done
  wait
done
python3 - "$out" "$threads" "$config" "$seconds" "$repeats" "$ncores" <<'PY'
import csv, json, os, statistics, sys
out, threads, config = sys.argv[1], [int(t) for t in sys.argv[2].split(",")], sys.argv[3]
seconds, repeats, ncores = float(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6])
# per run: whole-run steps/s and the median of its per-log-interval rates (first second dropped)
def median_rate(path):
    rates = [float(r["steps_per_s"]) for r in csv.DictReader(open(path)) if float(r["wall_s"]) >= 1.0]
    return statistics.median(rates[:-1]) if len(rates) > 2 else float("nan")
print(f"{config}, {seconds:g} s per run, {repeats} interleaved rounds (seeds 0..{repeats - 1}), {os.cpu_count()} cores")
print(f"{'threads':>7} {'steps/s (median of runs)':>25} {'vs 1':>6} {'median interval rate':>21} {'vs 1':>6}   runs")
base = base_med = None
for n in threads:
    runs = [os.path.join(out, f"threads{n}-r{r}") for r in range(repeats)]
    whole = statistics.median(json.load(open(os.path.join(d, "summary.json")))["steps_per_s"] for d in runs)
    med = statistics.median(median_rate(os.path.join(d, "metrics.csv")) for d in runs)
    each = " ".join(f"{json.load(open(os.path.join(d, 'summary.json')))['steps_per_s'] / 1e6:.2f}M" for d in runs)
    if base is None:
        base, base_med = whole, med
    print(f"{n:>7} {whole:25.0f} {whole / base:5.2f}x {med:21.0f} {med / base_med:5.2f}x   {each}")
ceiling = statistics.median(
    sum(json.load(open(os.path.join(out, f"ceiling-r{r}-p{p}", "summary.json")))["steps_per_s"] for p in range(ncores))
    for r in range(repeats))
print(f"machine ceiling: {ncores} independent 1-thread processes at once: {ceiling:.0f} steps/s in all, "
      f"{ceiling / base:.2f}x the 1-thread run (median of rounds)")
rate = lambda d: json.load(open(os.path.join(out, d, "summary.json")))["steps_per_s"]
per_core = [statistics.median(rate(f"core{p}-r{r}") for r in range(repeats)) for p in range(ncores)]
core_mean = statistics.mean(per_core)
print(f"1 thread pinned to each core in turn (median of rounds): "
      + ", ".join(f"core {p} {v / 1e6:.2f}M" for p, v in enumerate(per_core))
      + f"; mean {core_mean / 1e6:.2f}M (fastest / slowest {max(per_core) / min(per_core):.2f}x)")
for n in threads[1:]:
    whole = statistics.median(rate(f"threads{n}-r{r}") for r in range(repeats))
    used = min(n, ncores)
    print(f"{n:>3} threads vs the mean core: {whole / core_mean:.2f}x, efficiency {100 * whole / (core_mean * used):.0f}% "
          f"of {used} x the mean core")
PY

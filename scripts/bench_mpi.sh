#!/usr/bin/env bash
# Ranks against threads (issue 21, docs/DISTRIBUTED.md): R ranks x T threads against one
# process of R x T threads, over shared memory and TCP loopback.
#   throughput: --seconds S runs with an unreachable target (steps/s, summary.json)
#   time to solve: seeds 0..N-1 until solved or --max-seconds
# Usage: scripts/bench_mpi.sh [--config configs/cartpole_a3c.yaml] [--ranks 2] [--threads 8]
#                             [--seeds 3] [--seconds 8] [--max-seconds 60] [--out DIR]
# Prints one line per run and a summary; runs niced (the machine may be shared: say so).
set -euo pipefail
cd "$(dirname "$0")/.."
config=configs/cartpole_a3c.yaml ranks=2 threads=8 seeds=3 seconds=8 max_seconds=60 out=""
while [ $# -gt 0 ]; do
  case $1 in
    --config) config=$2; shift 2 ;;
    --ranks) ranks=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --max-seconds) max_seconds=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "bench_mpi.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
out=${out:-$(mktemp -d /tmp/bench_mpi.XXXXXX)}
mkdir -p "$out"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
total=$((ranks * threads))
bin=build/asyncrl
csv=$out/bench_mpi.csv
echo "layout,transport,kind,seed,solved,solved_at_s,solved_at_steps,steps_per_s,cross_rank_staleness_mean,rank_exchange_ms,rank_comm_cpu_share,bytes_per_s" >"$csv"

field() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); v=d.get(sys.argv[2], ''); print(v if not isinstance(v, list) else ' '.join('%.4g' % x for x in v))" "$1" "$2"; }
record() {  # layout transport kind seed dir
  local s=$5/summary.json
  local row="$1,$2,$3,$4,$(field "$s" solved),$(field "$s" solved_at_s),$(field "$s" solved_at_steps),$(field "$s" steps_per_s),$(field "$s" cross_rank_staleness_mean),$(field "$s" rank_exchange_ms),$(field "$s" rank_comm_cpu_share),$(field "$s" rank_bytes_per_s)"
  echo "$row" >>"$csv"
  echo "$row"
}
run_one() {  # layout transport kind seed extra...
  local layout=$1 transport=$2 kind=$3 seed=$4
  shift 4
  local dir=$out/$layout.$transport.$kind.$seed
  rm -rf "$dir"
  if [ "$layout" = "1x$total" ]; then
    nice -n 10 "$bin" train "$config" --threads "$total" --seed "$seed" --quiet --run-dir "$dir" "$@" >/dev/null 2>&1 || true
  else
    local btl=(--mca btl self,vader)
    [ "$transport" = tcp ] && btl=(--mca btl tcp,self --mca btl_tcp_if_include lo --mca oob_tcp_if_include lo)
    nice -n 10 timeout -k 5 $((max_seconds + 60)) mpirun -np "$ranks" "${btl[@]}" --bind-to none "$bin" train "$config" \
      --threads "$threads" --seed "$seed" --quiet --run-dir "$dir" "$@" >/dev/null 2>&1 || true
  fi
  record "$layout" "$transport" "$kind" "$seed" "$dir"
}

echo "bench_mpi: $config, ${ranks}x$threads against 1x$total, $(date -u +%FT%TZ), load $(cut -d' ' -f1-3 /proc/loadavg)"
for seed in $(seq 0 $((seeds - 1))); do
  # interleaved, so that a change in the machine's load hits every layout alike
  run_one "1x$total" - throughput "$seed" --target-return 1e9 --max-seconds "$seconds"
  run_one "${ranks}x$threads" shm throughput "$seed" --target-return 1e9 --max-seconds "$seconds"
  run_one "${ranks}x$threads" tcp throughput "$seed" --target-return 1e9 --max-seconds "$seconds"
  run_one "1x$total" - solve "$seed" --max-seconds "$max_seconds"
  run_one "${ranks}x$threads" shm solve "$seed" --max-seconds "$max_seconds"
  run_one "${ranks}x$threads" tcp solve "$seed" --max-seconds "$max_seconds"
done
python3 - "$csv" "$ranks" "$threads" "$total" <<'EOF'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
ranks, threads, total = sys.argv[2:5]
def med(xs):
    xs = [float(x) for x in xs if x not in ('', 'nan', 'None')]
    return statistics.median(xs) if xs else float('nan')
base = med(r['steps_per_s'] for r in rows if r['layout'] == f'1x{total}' and r['kind'] == 'throughput')
print(f"1x{total}: median {base:,.0f} steps/s")
for t in ('shm', 'tcp'):
    m = med(r['steps_per_s'] for r in rows if r['transport'] == t and r['kind'] == 'throughput')
    print(f"{ranks}x{threads} {t}: median {m:,.0f} steps/s, ratio {m / base:.2f}")
for layout, t in ((f'1x{total}', '-'), (f'{ranks}x{threads}', 'shm'), (f'{ranks}x{threads}', 'tcp')):
    sel = [r for r in rows if r['layout'] == layout and r['transport'] == t and r['kind'] == 'solve']
    solved = [r for r in sel if r['solved'] == 'True']
    times = ', '.join(r['solved_at_s'][:5] if r['solved'] == 'True' else 'not solved' for r in sel)
    print(f"{layout} {t} solve: {len(solved)}/{len(sel)} solved, median {med(r['solved_at_s'] for r in solved):.2f} s ({times})")
EOF
echo "bench_mpi: rows in $csv"

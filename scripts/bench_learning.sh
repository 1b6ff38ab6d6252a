#!/usr/bin/env bash
# Learning benchmark: trains each CONFIG once per seed and prints, per seed and as a median,
# the wall seconds and env steps to solve (mean of the last 100 episodes >= target). With
# several configs the seeds run interleaved (A seed 0, B seed 0, A seed 1, ...), so a
# shared machine's passing load hits every config alike, and the last lines compare each
# config's medians with the first one's.
#
#   scripts/bench_learning.sh CONFIG [CONFIG...] [--seeds N] [--first-seed S] [--out DIR] [-- extra train args]
#
# Examples: scripts/bench_learning.sh configs/cartpole_a3c.yaml --seeds 3
#           scripts/bench_learning.sh configs/cartpole_a3c.yaml configs/cartpole_acer.yaml --seeds 3
# Exit status: 0 when every seed of every config solved, 1 otherwise, 2 for bad arguments.
# ASYNCRL_BIN=path runs another asyncrl binary (default ./build/asyncrl).
#
#   scripts/bench_learning.sh --table [--seeds N] [--max-seconds S] [--only REGEX] [--long]
#                                     [--render-only] [--dry-run]
# runs every (env, algorithm) cell of docs/RESULTS.md over N seeds (3), each seed under
# min(S, the row's budget) seconds, keeping finished seeds in out/results/cells.jsonl
# (resumable), and rewrites docs/RESULTS.md; scripts/results_table.py documents it.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--table" ]; then
  shift
  [ -x "${ASYNCRL_BIN:-build/asyncrl}" ] || ./scripts/build.sh
  exec python3 scripts/results_table.py "$@"
fi
usage="usage: $0 CONFIG [CONFIG...] [--seeds N] [--first-seed S] [--out DIR] [-- extra train args]"
configs=()
seeds=3; first=0; out=""
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds=$2; shift 2 ;;
    --first-seed) first=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    -*) echo "$0: unknown argument '$1'" >&2; exit 2 ;;
    *) configs+=("$1"); shift ;;
  esac
done
[ ${#configs[@]} -gt 0 ] || { echo "$usage" >&2; exit 2; }
[[ "$seeds" =~ ^[1-9][0-9]*$ ]] || { echo "$0: --seeds must be a positive integer, got '$seeds'" >&2; exit 2; }
[[ "$first" =~ ^[0-9]+$ ]] || { echo "$0: --first-seed must be a non-negative integer, got '$first'" >&2; exit 2; }
names=()
for c in "${configs[@]}"; do
  [ -f "$c" ] || { echo "$0: cannot read config '$c'" >&2; exit 2; }
  names+=("$(basename "$c" .yaml)")
done
[ -x build/asyncrl ] || ./scripts/build.sh
tag=$(IFS=+; echo "${names[*]}")
out=${out:-out/bench_learning/$tag-$(date -u +%Y%m%d-%H%M%S)}
mkdir -p "$out"

for ((s = first; s < first + seeds; s++)); do
  for i in "${!configs[@]}"; do
    dir="$out/${names[$i]}/seed$s"
    mkdir -p "$out/${names[$i]}"
    "${ASYNCRL_BIN:-./build/asyncrl}" train "${configs[$i]}" --seed "$s" --run-dir "$dir" --quiet "${extra[@]}" \
      >"$out/${names[$i]}/seed$s.log" 2>&1 || true
  done
done

python3 - "$out" "$first" "$seeds" "${configs[@]}" <<'PY'
import json, os, statistics, sys
out, first, seeds, configs = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4:]
medians = []
all_solved = True
for config in configs:
    name = os.path.splitext(os.path.basename(config))[0]
    rows = []
    print(f"== {config}")
    print(f"{'seed':>4} {'solved':>6} {'seconds':>9} {'env_steps':>10} {'steps/s':>9} {'final_mean100':>13}")
    for s in range(first, first + seeds):
        path = os.path.join(out, name, f"seed{s}", "summary.json")
        if not os.path.exists(path):
            print(f"{s:>4}  (no summary.json; see {out}/{name}/seed{s}.log)")
            rows.append(None)
            continue
        j = json.load(open(path))
        rows.append(j)
        sec = j["solved_at_s"] if j["solved"] else float("nan")
        steps = j["solved_at_steps"] if j["solved"] else -1
        print(f"{s:>4} {str(j['solved']):>6} {sec:9.2f} {steps:10d} {j['steps_per_s']:9.0f} {j['final_mean_return_100']:13.1f}")
    solved = [r for r in rows if r and r["solved"]]
    print(f"solved {len(solved)}/{seeds} seeds of {config}")
    if len(solved) == seeds:
        m = (statistics.median(r["solved_at_s"] for r in solved), statistics.median(r["solved_at_steps"] for r in solved))
        print(f"median time to solve: {m[0]:.2f} s, median env steps: {m[1]:.0f}, "
              f"median steps/s: {statistics.median(r['steps_per_s'] for r in solved):.0f}")
        medians.append((config, m))
    else:
        print("median time to solve: not all seeds solved")
        medians.append((config, None))
        all_solved = False
if len(configs) > 1 and medians[0][1] is not None:
    base = medians[0][1]
    print(f"== against {configs[0]} (median seconds {base[0]:.2f}, median env steps {base[1]:.0f})")
    for config, m in medians[1:]:
        if m is None:
            print(f"{config}: not all seeds solved")
        else:
            print(f"{config}: time {m[0] / base[0]:.2f}x, env steps {m[1] / base[1]:.2f}x")
sys.exit(0 if all_solved else 1)
PY

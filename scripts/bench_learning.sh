#!/usr/bin/env bash
# Learning benchmark: trains CONFIG once per seed and prints, per seed and as a median,
# the wall seconds and env steps to solve (mean of the last 100 episodes >= target).
#
#   scripts/bench_learning.sh CONFIG [--seeds N] [--first-seed S] [--out DIR] [-- extra train args]
#
# Example: scripts/bench_learning.sh configs/cartpole_a3c.yaml --seeds 3
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 1 ]; then
  echo "usage: $0 CONFIG [--seeds N] [--first-seed S] [--out DIR] [-- extra train args]" >&2
  exit 2
fi
config=$1; shift
seeds=3; first=0; out=""
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds=$2; shift 2 ;;
    --first-seed) first=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) echo "$0: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -f "$config" ] || { echo "$0: cannot read config '$config'" >&2; exit 2; }
[ -x build/asyncrl ] || ./scripts/build.sh
name=$(basename "$config" .yaml)
out=${out:-out/bench_learning/$name-$(date -u +%Y%m%d-%H%M%S)}
mkdir -p "$out"

for ((s = first; s < first + seeds; s++)); do
  dir="$out/seed$s"
  ./build/asyncrl train "$config" --seed "$s" --run-dir "$dir" --quiet "${extra[@]}" >"$out/seed$s.log" 2>&1 || true
done

python3 - "$out" "$first" "$seeds" "$config" <<'PY'
import json, os, statistics, sys
out, first, seeds, config = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
rows = []
print(f"{'seed':>4} {'solved':>6} {'seconds':>9} {'env_steps':>10} {'steps/s':>9} {'final_mean100':>13}")
for s in range(first, first + seeds):
    path = os.path.join(out, f"seed{s}", "summary.json")
    if not os.path.exists(path):
        print(f"{s:>4}  (no summary.json; see {out}/seed{s}.log)")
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
    print(f"median time to solve: {statistics.median(r['solved_at_s'] for r in solved):.2f} s, "
          f"median env steps: {statistics.median(r['solved_at_steps'] for r in solved):.0f}, "
          f"median steps/s: {statistics.median(r['steps_per_s'] for r in solved):.0f}")
else:
    print("median time to solve: not all seeds solved")
    sys.exit(1)
PY

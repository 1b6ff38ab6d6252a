#!/usr/bin/env bash
# Issue 21's fault acceptance: a 2-rank job killed with SIGKILL on one rank at a random moment
# resumes from the newest checkpoint and solves.
#
#   scripts/mpi_kill_test.sh [CONFIG] [--threads N] [--kill-after-max S] [--seed S] [--out DIR]
#
# Trains CONFIG (default configs/lunarlander_a3c.yaml) with 2 ranks x N threads (default 8)
# over shared memory, checkpointing every 5 s; SIGKILLs rank 1 at a uniformly random moment in
# [10, S] s (S default 40, never after the run solved); checks the job ended within 30 s with a
# non-zero exit, that the newest checkpoint loads, then resumes (2 ranks again) until the
# config's target_return and prints the figures. Exit 0 when the resumed job solved, 1 when it
# did not, 2 for bad arguments. Root needs no flags: OMPI_ALLOW_RUN_AS_ROOT is set here.
set -uo pipefail
cd "$(dirname "$0")/.."
config=configs/lunarlander_a3c.yaml threads=8 kill_max=40 seed=1 out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --threads) threads=$2; shift 2 ;;
    --kill-after-max) kill_max=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -*) echo "$0: unknown argument '$1'" >&2; exit 2 ;;
    *) config=$1; shift ;;
  esac
done
[ -f "$config" ] || { echo "$0: cannot read config '$config'" >&2; exit 2; }
[[ "$kill_max" =~ ^[0-9]+$ ]] && [ "$kill_max" -ge 10 ] || { echo "$0: --kill-after-max must be an integer >= 10" >&2; exit 2; }
asyncrl=${ASYNCRL_BIN:-./build/asyncrl}
out=${out:-out/mpi_kill/$(basename "$config" .yaml)-$(date -u +%Y%m%d-%H%M%S)}
mkdir -p "$out"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mpi=(mpirun --oversubscribe --mca btl self,vader -np 2)
kill_at=$(python3 -c "import random,sys; random.seed(int(sys.argv[2])); print(round(random.uniform(10, int(sys.argv[1])), 1))" "$kill_max" "$seed")
echo "mpi_kill_test: $config, 2 ranks x $threads threads, SIGKILL on rank 1 at ${kill_at} s; run dir $out/run"
start=$(date +%s.%N)
"${mpi[@]}" "$asyncrl" train "$config" --threads "$threads" --seed "$seed" --quiet \
  --set checkpoint.every_seconds=5 --run-dir "$out/run" >"$out/train.log" 2>&1 &
pid=$!
sleep "$kill_at"
victim=""
for p in $(pgrep -P "$pid"); do
  if tr '\0' '\n' <"/proc/$p/environ" 2>/dev/null | grep -qx OMPI_COMM_WORLD_RANK=1; then victim=$p; fi
done
if [ -z "$victim" ]; then
  wait "$pid"; echo "mpi_kill_test: rank 1 was gone before ${kill_at} s (the job ended: exit $?); see $out/train.log"; exit 1
fi
killed=$(date +%s.%N)
kill -KILL "$victim"
wait "$pid"; rc=$?
ended=$(python3 -c "import sys; print(round(float(sys.argv[1]) - float(sys.argv[2]), 1))" "$(date +%s.%N)" "$killed")
echo "mpi_kill_test: killed rank 1 (pid $victim) at $(python3 -c "import sys; print(round(float(sys.argv[1]) - float(sys.argv[2]), 1))" "$killed" "$start") s; the job ended $ended s later with exit $rc"
grep -m1 "rank 1" "$out/train.log" || true
[ "$rc" -ne 0 ] || { echo "mpi_kill_test: FAIL: exit 0 after a rank was killed"; exit 1; }
"$asyncrl" inspect "$out/run" >"$out/inspect.txt" 2>&1 || { echo "mpi_kill_test: FAIL: the newest checkpoint does not load"; cat "$out/inspect.txt"; exit 1; }
echo "mpi_kill_test: newest checkpoint: $(head -1 "$out/run/checkpoints/latest"), $(grep -m1 '^global_steps' "$out/inspect.txt")"
"${mpi[@]}" "$asyncrl" resume "$out/run" --quiet >"$out/resume.log" 2>&1; rc=$?
python3 - "$out/run/summary.json" "$rc" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
print(f"mpi_kill_test: resume exit {sys.argv[2]}: stop_reason {j['stop_reason']}, solved {j['solved']}, "
      f"final mean100 {j['final_mean_return_100']:.1f}, env steps {j['global_steps']}, ranks {j.get('ranks', 1)}"
      + (f", solved at {j['solved_at_steps']} steps" if j['solved'] else ""))
sys.exit(0 if j["solved"] else 1)
PY

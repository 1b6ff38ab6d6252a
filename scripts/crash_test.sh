#!/usr/bin/env bash
# Crash test of checkpoint/resume: starts CONFIG with a short checkpoint interval, kills it
# with SIGKILL at random moments, resumes it each time, lets the last resume run to the
# end, and checks that
#   - every resume succeeded (no resume failed to start or load),
#   - the checkpoint named by `latest` passed its CRC checks after every kill,
#   - progress never went back by more than one checkpoint interval (plus log slack),
#   - the final summary.json exists, reached max_steps, and episodes.csv has exactly one
#     row per counted episode (no row duplicated or lost across resumes).
# Prints a one-line verdict; exits non-zero on any failure.
#
#   scripts/crash_test.sh CONFIG [--kills 10] [--threads 16] [--max-steps 150000000] [--interval 1] [--seed S]
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 1 ]; then
  echo "usage: $0 CONFIG [--kills 10] [--threads 16] [--max-steps N] [--interval S] [--seed S]" >&2
  exit 2
fi
config=$1; shift
kills=10; threads=16; max_steps=150000000; interval=1; seed=$RANDOM
while [ $# -gt 0 ]; do
  case "$1" in
    --kills) kills=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --max-steps) max_steps=$2; shift 2 ;;
    --interval) interval=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    *) echo "$0: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -f "$config" ] || { echo "$0: cannot read config '$config'" >&2; exit 2; }
[ -x build/asyncrl ] || ./scripts/build.sh
bin=./build/asyncrl
dir=out/crash_test/$(basename "$config" .yaml)-$(date -u +%Y%m%d-%H%M%S)
mkdir -p "$(dirname "$dir")"
log="$dir.log"
RANDOM=$seed
fail() { echo "crash_test: FAIL: $*"; echo "  (run directory $dir, log $log)"; exit 1; }

"$bin" train "$config" --run-dir "$dir" --threads "$threads" --max-steps "$max_steps" --quiet \
  --set checkpoint.every_seconds="$interval" --set runtime.stop_on_target=false >>"$log" 2>&1 &
pid=$!
# the first kill comes after the first checkpoint (before it there is nothing to resume,
# and a big replay can take longer than the interval to write)
for ((w = 0; w < 600; w++)); do
  [ -f "$dir/checkpoints/latest" ] && break
  kill -0 "$pid" 2>/dev/null || fail "the run ended before its first checkpoint (see log)"
  sleep 0.1
done
[ -f "$dir/checkpoints/latest" ] || fail "no checkpoint within 60 s"
max_lost=0
for ((k = 1; k <= kills; k++)); do
  # a random moment 1.5..4 s into this session
  sleep "$(awk -v r=$RANDOM 'BEGIN { printf "%.2f", 1.5 + 2.5 * r / 32767 }')"
  kill -0 "$pid" 2>/dev/null || fail "the run ended before kill $k (raise --max-steps)"
  # progress the run had shown just before the kill (the last metrics row)
  shown=$(tail -n 1 "$dir/metrics.csv" | cut -d, -f1)
  kill -KILL "$pid"
  wait "$pid" 2>/dev/null || true
  latest=$(cat "$dir/checkpoints/latest" 2>/dev/null) || fail "no checkpoints/latest after kill $k"
  info=$("$bin" inspect "$dir/checkpoints/$latest" 2>&1) || fail "kill $k: $latest failed its checks: $info"
  saved=$(echo "$info" | awk '/^wall_s:/ { print $2 }')
  lost=$(awk -v a="$shown" -v b="$saved" 'BEGIN { d = a - b; print (d > 0 ? d : 0) }')
  max_lost=$(awk -v a="$lost" -v b="$max_lost" 'BEGIN { print (a > b ? a : b) }')
  # one interval, plus the metrics row's age (<= 1 log interval) and scheduling slack
  awk -v l="$lost" -v i="$interval" 'BEGIN { exit !(l <= i + 1.5) }' ||
    fail "kill $k: progress went back ${lost} s (checkpoint at ${saved} s, shown ${shown} s)"
  echo "kill $k: shown ${shown} s, resumed from $latest at ${saved} s (lost ${lost} s)" >>"$log"
  "$bin" resume "$dir" --quiet >>"$log" 2>&1 &
  pid=$!
  sleep 0.3
  kill -0 "$pid" 2>/dev/null || { wait "$pid" && true; fail "resume after kill $k did not start (see log)"; }
done
wait "$pid" || fail "the final resume exited with $?"
[ -f "$dir/summary.json" ] || fail "no summary.json"
python3 - "$dir" "$max_steps" "$kills" "$max_lost" "$interval" <<'PY' || exit 1
import json, sys
d, max_steps, kills, max_lost, interval = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5]
j = json.load(open(f"{d}/summary.json"))
rows = sum(1 for _ in open(f"{d}/episodes.csv")) - 1
steps = [int(l.split(",")[1]) for l in list(open(f"{d}/episodes.csv"))[1:]]
problems = []
if j["stop_reason"] != "max_steps" or j["global_steps"] < max_steps:
    problems.append(f"final run stopped by {j['stop_reason']} at {j['global_steps']} steps")
if rows != j["episodes"]:
    problems.append(f"episodes.csv has {rows} rows, the run counted {j['episodes']} episodes")
if not j["resumed"]:
    problems.append("final summary is not from a resumed session")
if problems:
    print("crash_test: FAIL: " + "; ".join(problems)); sys.exit(1)
print(f"crash_test: PASS: {kills} SIGKILLs, {kills} resumes, latest checkpoint valid after every kill, "
      f"at most {float(max_lost):.2f} s of progress lost (interval {interval} s), final {j['global_steps']} steps, "
      f"{rows} episode rows = {j['episodes']} episodes, params_sha256 {j['params_sha256'][:12]}")
PY

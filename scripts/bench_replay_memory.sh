#!/usr/bin/env bash
# Replay memory at full replay: trains CONFIG (a pixel DQN or ACER config; default
# configs/carracing_dqn.yaml) until every worker has stored more steps than its replay
# holds, then prints the peak resident set size (summary.json's peak_rss_mib), the steps
# each worker stored (from episodes.csv) and the bytes-per-step arithmetic of the replay.
#
#   scripts/bench_replay_memory.sh [CONFIG] [--threads 16] [--out DIR] [-- extra train args]
#
# To fill quickly, a DQN config runs with dqn.replay_start at half the capacity (random
# actions, no learning before it) and dqn.update_every=64; learning runs from then on, so
# the peak includes the batches, activations and gradients of 16 learning workers.
# Exit status: 0 when every worker's replay filled, 1 otherwise, 2 for bad arguments.
set -euo pipefail
cd "$(dirname "$0")/.."
config=configs/carracing_dqn.yaml
if [ $# -gt 0 ] && [[ "$1" != -* ]]; then config=$1; shift; fi
threads=16; out=""; extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --threads) threads=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) echo "$0: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -f "$config" ] || { echo "$0: cannot read config '$config'" >&2; exit 2; }
[[ "$threads" =~ ^[1-9][0-9]*$ ]] || { echo "$0: --threads must be a positive integer, got '$threads'" >&2; exit 2; }
algo=$(awk '/^algo:/{print $2}' "$config")
capacity=$(awk '/^ *replay_capacity:/{print $2; exit}' "$config")
case "$algo" in
  dqn) fill=(--set "dqn.replay_start=$((capacity / 2))" --set dqn.update_every=64) ;;
  acer) fill=() ;;
  *) echo "$0: $config is algo '$algo'; this measures a replay (dqn or acer)" >&2; exit 2 ;;
esac
[[ "$capacity" =~ ^[0-9]+$ ]] || { echo "$0: no replay_capacity in $config" >&2; exit 2; }
[ -x build/asyncrl ] || ./scripts/build.sh
out=${out:-out/bench_replay_memory/$(basename "$config" .yaml)-$(date -u +%Y%m%d-%H%M%S)}
mkdir -p "$(dirname "$out")"
steps=$((threads * capacity * 9 / 8))  # 12.5% over, for the slowest worker
echo "$config: $threads workers x $capacity steps of replay; training to $steps env steps"
./build/asyncrl train "$config" --threads "$threads" --max-steps "$steps" --max-seconds 0 \
  --set runtime.stop_on_target=false "${fill[@]}" --run-dir "$out" --plain "${extra[@]}" >"$out.log" 2>&1
python3 - "$out" "$capacity" "$threads" "$config" <<'PY'
import collections, csv, json, os, sys
out, capacity, threads, config = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
summary = json.load(open(os.path.join(out, "summary.json")))
stored = collections.Counter()
for row in csv.DictReader(open(os.path.join(out, "episodes.csv"))):
    stored[int(row["worker"])] += int(row["length"])
counts = [stored.get(w, 0) for w in range(threads)]
cfg = open(os.path.join(out, "config.yaml")).read()
size = 84
for line in cfg.splitlines():
    if line.strip().startswith("pixel_size:"):
        size = int(line.split(":")[1])
frame = size * size
# DQN's transition replay per entry: the newest frame (uint8), action (int32), reward
# (float), flags (byte); ACER's trajectory replay per step: frame, action, reward, mu of
# every action (float) -- see TrajectoryReplay::BytesPerStep for the exact figure.
actions = int(summary["model"].rsplit("(", 1)[1].split(")")[0]) if "(" in summary["model"] else 0
if summary["algo"] == "acer":
    extra, what = 4 + 4 + 4 * actions, f"action, reward, mu of {actions} actions"
else:
    extra, what = 4 + 4 + 1, "action, reward, flags"
per_step = frame + extra
replay = per_step * capacity * threads
peak = summary["peak_rss_mib"] * 2**20
print(f"steps stored per worker (finished episodes): min {min(counts):,}, max {max(counts):,}")
print(f"replay arithmetic ({summary['algo']}): {frame:,} B frame + {extra} B {what} = {per_step:,} B/step"
      f" x {capacity:,} x {threads} = {replay / 1e9:.2f} GB ({replay / 2**30:.2f} GiB)")
print(f"peak RSS: {summary['peak_rss_mib']:.0f} MiB = {peak / 2**30:.2f} GiB"
      f" (the rest beyond the replay: {(peak - replay) / 2**20:.0f} MiB of networks, batches, code)")
full = min(counts) >= capacity
print("every replay full" if full else f"NOT every replay full (need {capacity:,} per worker)")
sys.exit(0 if full else 1)
PY

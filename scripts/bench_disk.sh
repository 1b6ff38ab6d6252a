#!/usr/bin/env bash
# Disk use of a run at a config's defaults: how many bytes per hour each file of the run
# directory grows by, how often and how large the checkpoints are, and what a 24-hour run
# would hold on disk.
#
#   scripts/bench_disk.sh CONFIG [SECONDS] [--bin PATH] [--markdown] [-- extra train args]
#
# The run keeps going after it solves (runtime.stop_on_target=false), so that the rate is
# that of a long run; everything else is the config's own. Log rates are the growth over
# the second half of the run (sizes sampled once a second), past the one-off start
# (episodes.csv keeps a session's first 10,000 episodes whole).
# Projection for 24 h: logs grow linearly, checkpoints occupy checkpoint.keep files of the
# newest size (their rewrite volume per hour is reported apart: it is wear, not occupancy).
set -euo pipefail
cd "$(dirname "$0")/.."

config="" seconds=30 bin=build/asyncrl markdown=0 extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin="$2"; shift 2 ;;
    --markdown) markdown=1; shift ;;
    --) shift; extra=("$@"); break ;;
    *) if [ -z "$config" ]; then config="$1"; else seconds="$1"; fi; shift ;;
  esac
done
if [ -z "$config" ]; then
  echo "usage: scripts/bench_disk.sh CONFIG [SECONDS] [--bin PATH] [--markdown] [-- extra train args]" >&2
  exit 2
fi
[ -f "$config" ] || { echo "bench_disk: no config '$config'" >&2; exit 2; }
[ -x "$bin" ] || { echo "bench_disk: no asyncrl binary at '$bin' (build it: scripts/build.sh)" >&2; exit 2; }

dir=$(mktemp -d /tmp/asyncrl-disk.XXXXXX)
trap 'rm -rf "$dir"' EXIT
"$bin" train "$config" --max-seconds "$seconds" --run-dir "$dir/run" --quiet \
  --set runtime.stop_on_target=false "${extra[@]}" >"$dir/out.txt" 2>&1 &
pid=$!
# the logs' sizes once a second: their growth rate is measured over the second half of the
# run, past the start (episodes.csv keeps a session's first 10,000 episodes whole, a one-off)
: >"$dir/sizes.txt"
t0=$(date +%s.%N)
while kill -0 "$pid" 2>/dev/null; do
  now=$(date +%s.%N)
  sizes=""
  for f in episodes.csv metrics.csv eval.csv; do
    sizes="$sizes $(stat -c %s "$dir/run/$f" 2>/dev/null || echo 0)"
  done
  echo "$(awk -v a="$now" -v b="$t0" 'BEGIN { printf "%.3f", a - b }')$sizes" >>"$dir/sizes.txt"
  sleep 1
done
wait "$pid" || { echo "bench_disk: the run failed:" >&2; tail -5 "$dir/out.txt" >&2; exit 1; }

/usr/bin/python3 - "$dir/run" "$config" "$markdown" <<'EOF'
import json, os, sys
run, config, markdown = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
s = json.load(open(os.path.join(run, "summary.json")))
wall = float(s["wall_s"])
def size(name):
    p = os.path.join(run, name)
    return os.path.getsize(p) if os.path.exists(p) else 0
names = ("episodes.csv", "metrics.csv", "eval.csv")
logs = {n: size(n) for n in names}
# growth per second over the second half of the samples (the steady rate)
samples = [list(map(float, l.split())) for l in open(os.path.join(os.path.dirname(run), "sizes.txt")) if l.strip()]
slope = {}
if len(samples) >= 4:
    a, b = samples[len(samples) // 2], samples[-1]
    for i, n in enumerate(names):
        slope[n] = max(b[i + 1] - a[i + 1], 0.0) / max(b[0] - a[0], 1e-9)
else:
    slope = {n: logs[n] / wall for n in names}
ck = os.path.join(run, "checkpoints")
files = sorted(f for f in os.listdir(ck) if f.startswith("ckpt-")) if os.path.isdir(ck) else []
ck_size = max((os.path.getsize(os.path.join(ck, f)) for f in files), default=0)
written = int(s.get("checkpoints_written", len(files)))
keep = len(files)
try:
    import yaml  # noqa: F401  (not needed: keep comes from the files the run kept)
except ImportError:
    pass
# the final checkpoint is written at the end; the periodic ones come every every_seconds
periodic = max(written - 1, 0)
per_h = lambda b: b / wall * 3600.0
log_h = sum(slope[n] * 3600.0 for n in names)
ck_rewrite_h = per_h(periodic * ck_size)
# occupancy of a day-long run: checkpoint.keep files (at least the ones kept now)
cfg_keep, every_s = None, 0.0
section = ""
for line in open(os.path.join(run, "config.yaml")):
    if line and not line.startswith(" "):
        section = line.strip().rstrip(":")
    t = line.strip()
    if section == "checkpoint" and t.startswith("keep:"):
        cfg_keep = int(t.split(":")[1])
    if section == "checkpoint" and t.startswith("every_seconds:"):
        every_s = float(t.split(":")[1])
# rewritten every checkpoint.every_seconds, at the newest size
if every_s > 0:
    ck_rewrite_h = ck_size * 3600.0 / every_s
day_logs = sum(logs.values()) + log_h * (24 - wall / 3600.0)
day_ck = (cfg_keep or keep) * ck_size
def h(b):
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if abs(b) < 1000 or unit == "TB":
            return f"{b:.1f} {unit}" if unit != "B" else f"{b:.0f} B"
        b /= 1000.0
name = os.path.basename(config)
if markdown:
    print(f"| {name} | {wall:.0f} | {h(slope['episodes.csv'] * 3600)} | {h(slope['metrics.csv'] * 3600)} | "
          f"{h(slope['eval.csv'] * 3600)} | {h(ck_size)} x {cfg_keep or keep} | {h(ck_rewrite_h)} | "
          f"{h(day_logs)} | {h(day_logs + day_ck)} |")
else:
    print(f"bench_disk: {name}, {wall:.1f} s, {s['global_steps']} steps, {s.get('episodes', '?')} episodes")
    for n, b in logs.items():
        print(f"  {n:14s} {h(b):>10s}  {h(slope[n] * 3600):>10s}/h (over the second half)")
    print(f"  checkpoints    {len(files)} kept (keep {cfg_keep}), newest {h(ck_size)}, "
          f"{periodic} periodic writes: {h(ck_rewrite_h)}/h rewritten")
    print(f"  24 h projection: logs {h(day_logs)}, checkpoints {h(day_ck)}, total {h(day_logs + day_ck)}")
EOF

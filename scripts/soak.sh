#!/usr/bin/env bash
# A soak test: trains CONFIG with 16 threads for MINUTES (past solving), sampling the
# process's resident set, its open file descriptors and the run directory's size every
# 10 s, and fails when
#   - the RSS grows more than 5% over its value at 2 minutes (a leak),
#   - any non-finite update appears (metrics.csv's nonfinite_updates),
#   - more checkpoints than checkpoint.keep are on disk in two samples running (one
#     sample may see the new file before the oldest is removed),
#   - the run does not end by itself with exit 0.
#
#   scripts/soak.sh CONFIG MINUTES [--out DIR] [--bin PATH] [-- extra train args]
#
# DIR (default out/soak/<config>-<time>) gets samples.csv, rss.png and the run directory.
set -euo pipefail
cd "$(dirname "$0")/.."

config="" minutes="" out="" bin=build/asyncrl extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) if [ -z "$config" ]; then config="$1"; else minutes="$1"; fi; shift ;;
  esac
done
if [ -z "$config" ] || [ -z "$minutes" ]; then
  echo "usage: scripts/soak.sh CONFIG MINUTES [--out DIR] [--bin PATH] [-- extra train args]" >&2
  exit 2
fi
[ -f "$config" ] || { echo "soak: no config '$config'" >&2; exit 2; }
[ -x "$bin" ] || { echo "soak: no asyncrl binary at '$bin' (scripts/build.sh builds it)" >&2; exit 2; }
name=$(basename "$config" .yaml)
[ -n "$out" ] || out="out/soak/$name-$(date -u +%Y%m%d-%H%M%S)"
mkdir -p "$out"
run="$out/run"
seconds=$(awk -v m="$minutes" 'BEGIN { printf "%d", m * 60 }')

"$bin" train "$config" --threads 16 --max-seconds "$seconds" --run-dir "$run" --plain \
  --set runtime.stop_on_target=false "${extra[@]}" >"$out/train.log" 2>&1 &
pid=$!
echo "t_s,rss_kib,fds,run_dir_bytes,checkpoints,nonfinite" >"$out/samples.csv"
start=$(date +%s)
while kill -0 "$pid" 2>/dev/null; do
  now=$(( $(date +%s) - start ))
  rss=$(awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status" 2>/dev/null || echo "")
  fds=$(ls "/proc/$pid/fd" 2>/dev/null | wc -l)
  size=$(du -sb "$run" 2>/dev/null | cut -f1 || echo 0)
  ckpts=$(ls "$run/checkpoints" 2>/dev/null | grep -c '^ckpt-.*\.bin$' || true)
  nonfinite=$(tail -n 1 "$run/metrics.csv" 2>/dev/null | cut -d, -f12 || echo "")
  [ -n "$rss" ] && echo "$now,$rss,$fds,$size,$ckpts,${nonfinite:-0}" >>"$out/samples.csv"
  sleep 10
done
set +e
wait "$pid"
rc=$?
set -e

/usr/bin/python3 - "$out" "$run" "$rc" <<'EOF'
import csv, json, os, sys
out, run, rc = sys.argv[1], sys.argv[2], int(sys.argv[3])
rows = [{k: float(v) if v not in ("", "nan") else 0.0 for k, v in r.items()} for r in csv.DictReader(open(f"{out}/samples.csv"))]
keep = 3
for line in open(f"{run}/config.yaml"):
    if line.strip().startswith("keep:"):
        keep = int(line.split(":")[1])
summary = json.load(open(f"{run}/summary.json")) if os.path.exists(f"{run}/summary.json") else {}
fails = []
if rc != 0:
    fails.append(f"the run exited {rc}")
after = [r for r in rows if r["t_s"] >= 120]
base = after[0]["rss_kib"] if after else float("nan")
peak = max((r["rss_kib"] for r in after), default=float("nan"))
if after and peak > 1.05 * base:
    fails.append(f"RSS grew {100 * (peak / base - 1):.1f}% after 2 minutes ({base / 1024:.0f} -> {peak / 1024:.0f} MiB)")
nonfinite = int(summary.get("nonfinite_updates", max((r["nonfinite"] for r in rows), default=0)))
if nonfinite:
    fails.append(f"{nonfinite} non-finite updates")
over = [i for i in range(1, len(rows)) if rows[i]["checkpoints"] > keep and rows[i - 1]["checkpoints"] > keep]
final_ckpts = len([f for f in os.listdir(f"{run}/checkpoints") if f.startswith("ckpt-")]) if os.path.isdir(f"{run}/checkpoints") else 0
if over or final_ckpts > keep:
    fails.append(f"more than checkpoint.keep={keep} checkpoints on disk")
last = rows[-1] if rows else {}
print(f"soak: {os.path.basename(run)} {len(rows)} samples over {last.get('t_s', 0):.0f} s; "
      f"RSS at 2 min {base / 1024:.1f} MiB, peak after {peak / 1024:.1f} MiB, at the end {last.get('rss_kib', 0) / 1024:.1f} MiB; "
      f"fds {min((r['fds'] for r in rows), default=0):.0f}..{max((r['fds'] for r in rows), default=0):.0f}; "
      f"run dir {last.get('run_dir_bytes', 0) / 1e6:.1f} MB; checkpoints on disk max {max((r['checkpoints'] for r in rows), default=0):.0f} "
      f"(keep {keep}), written {summary.get('checkpoints_written', '?')}; non-finite {nonfinite}; "
      f"{summary.get('global_steps', 0) / 1e9:.2f}G steps")
try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot([r["t_s"] / 60 for r in rows], [r["rss_kib"] / 1024 for r in rows], lw=1.2)
    ax.axvline(2, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("minutes"); ax.set_ylabel("RSS (MiB)"); ax.set_ylim(bottom=0)
    ax.set_title(f"soak: {os.path.basename(os.path.dirname(run + '/'))} RSS", fontsize=9)
    fig.tight_layout(); fig.savefig(f"{out}/rss.png", dpi=110)
except ImportError:
    print("soak: no matplotlib for /usr/bin/python3: rss.png not drawn (apt-get install python3-matplotlib)")
for f in fails:
    print("soak: FAIL:", f)
sys.exit(1 if fails else 0)
EOF

#!/usr/bin/env bash
# Issue 20's learning table: every MinAtar game with A3C, ACER and DQN (the paper's
# single-agent protocol, `dqn`, and our 16-worker asynchronous one, `dqn16`), 5M frames (the
# paper's budget; a MinAtar frame is one env step) or 30 minutes, over seeds; then the table
# (scripts/minatar_table.py) in docs/MINATAR_RESULTS.md.
#
#   scripts/bench_minatar.sh [--games asterix,breakout,freeway,seaquest,spaceinvaders]
#                            [--algos a3c,acer,dqn,dqn16] [--seeds 0,1,2] [--max-seconds 1800]
#                            [--max-steps 5000000] [--out out/minatar] [--table-only]
#
# Resumable: a cell whose run directory has a summary.json that ended by its limit
# (max_steps or max_seconds) is kept and not run again, so the table can be filled over
# several sessions or machines; an interrupted run is started again from scratch. Each run is
# `asyncrl train configs/minatar_<game>_<algo>.yaml` (dqn16: the dqn config with --threads 16)
# at `nice -n 10`; its curves.png stays in its run directory. The full table is 5 games x 4
# algorithms x 3 seeds = 60 runs of up to 30 minutes: about 20 hours on a 2-core machine.
set -euo pipefail
cd "$(dirname "$0")/.."
games=asterix,breakout,freeway,seaquest,spaceinvaders algos=a3c,acer,dqn,dqn16 seeds=0,1,2
max_seconds=1800 max_steps=5000000 out=out/minatar table_only=0
while [ $# -gt 0 ]; do
  case $1 in
    --games) games=$2; shift 2 ;;
    --algos) algos=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --max-seconds) max_seconds=$2; shift 2 ;;
    --max-steps) max_steps=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --table-only) table_only=1; shift ;;
    *) echo "bench_minatar.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
bin=${ASYNCRL_BIN:-build/asyncrl}
python=/usr/bin/python3
[ -x "$python" ] || python=python3
for g in ${games//,/ }; do
  for a in ${algos//,/ }; do
    [ -f "configs/minatar_${g}_${a%16}.yaml" ] || { echo "bench_minatar.sh: no configs/minatar_${g}_${a%16}.yaml (game '$g', algorithm '$a')" >&2; exit 2; }
  done
done
for s in ${seeds//,/ }; do
  [[ "$s" =~ ^[0-9]+$ ]] || { echo "bench_minatar.sh: seed '$s' is not a non-negative integer" >&2; exit 2; }
done
mkdir -p "$out"
finished() {  # run dir -> 0 when its summary says it ran to its limit
  [ -f "$1/summary.json" ] && "$python" - "$1/summary.json" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
sys.exit(0 if d.get("stop_reason") in ("max_steps", "max_seconds") else 1)
EOF
}
if [ "$table_only" = 0 ]; then
  echo "bench_minatar: games $games, algorithms $algos, seeds $seeds, $max_steps steps or $max_seconds s each -> $out ($(date -u +%FT%TZ), load $(cut -d' ' -f1-3 /proc/loadavg))"
  for s in ${seeds//,/ }; do
    for g in ${games//,/ }; do
      for a in ${algos//,/ }; do
        dir=$out/${g}_${a}_s$s
        if finished "$dir"; then
          echo "  $g $a seed $s: kept ($dir)"
          continue
        fi
        rm -rf "$dir"
        extra=()
        [ "$a" = dqn16 ] && extra=(--threads 16)
        echo "  $g $a seed $s: training ($(date -u +%T))"
        nice -n 10 "$bin" train "configs/minatar_${g}_${a%16}.yaml" "${extra[@]}" --seed "$s" \
          --max-steps "$max_steps" --max-seconds "$max_seconds" --set runtime.stop_on_target=false \
          --quiet --run-dir "$dir" >"$dir.log" 2>&1 || echo "  $g $a seed $s: exit $? (see $dir.log)"
      done
    done
  done
fi
"$python" scripts/minatar_table.py "$out" docs/MINATAR_RESULTS.md

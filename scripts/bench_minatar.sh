#!/usr/bin/env bash
# Issue 20's learning table: every MinAtar game with A3C, ACER and DQN (the paper's
# single-agent protocol, `dqn`, and our 16-worker asynchronous one, `dqn16`), 5M frames (the
# paper's budget; a MinAtar frame is one env step) or 30 minutes, over seeds; then the table
# (scripts/minatar_table.py) in docs/MINATAR_RESULTS.md.
#
#   scripts/bench_minatar.sh [--games asterix,breakout,freeway,seaquest,spaceinvaders]
#                            [--algos a3c,acer,dqn,dqn16] [--seeds 0,1,2] [--max-seconds 1800]
#                            [--max-steps 5000000] [--out out/minatar] [--table-only]
#                            [--doc docs/MINATAR_RESULTS.md] [--configs configs]
#                            [--summary README.md,docs/BENCHMARKS.md]
#
# Resumable: a cell is kept and not run again when it has a finished run (one that ended by
# max_steps or max_seconds) of the config as shipped now: a run directory here whose
# shipped_config.sha256 (the config file's sha256 when the run started, written beside it) is the
# config's, or a line of docs/MINATAR_runs.jsonl (committed: every finished run, so the table can
# be filled over several sessions or machines). A run of an earlier version of its config stays
# in the records (the table says it is not counted) and its directory is moved aside; an
# interrupted run of the config as shipped now (a signal: the trainer checkpoints and stops; or
# a kill) goes on from its newest checkpoint (`asyncrl resume`, whose max_steps and max_seconds
# count the whole run), and one without a checkpoint starts again. The compact table (medians and seeds) also goes
# between the minatar-summary lines of each --summary file (default README.md and
# docs/BENCHMARKS.md when --doc is the default, none otherwise; '' for none). Each run is
# `asyncrl train configs/minatar_<game>_<algo>.yaml` (dqn16: configs/minatar_<game>_dqn16.yaml)
# at `nice -n 10`; its curves.png stays in its run directory, and every run of the shipped
# configs is drawn into docs/minatar_curves.png (scripts/plot_minatar.py, beside --doc). The full table is 5 games x 4
# algorithms x 3 seeds = 60 runs of up to 30 minutes: about 20 hours on a 2-core machine.
set -euo pipefail
here=$PWD
cd "$(dirname "$0")/.."
games=asterix,breakout,freeway,seaquest,spaceinvaders algos=a3c,acer,dqn,dqn16 seeds=0,1,2
max_seconds=1800 max_steps=5000000 out=out/minatar table_only=0 doc=docs/MINATAR_RESULTS.md configs=configs
summary=default
path() { case $1 in /*) echo "$1" ;; *) echo "$here/$1" ;; esac; }  # a user's path, from where they ran us
while [ $# -gt 0 ]; do
  case $1 in
    --table-only) table_only=1; shift; continue ;;
    --games|--algos|--seeds|--max-seconds|--max-steps|--out|--doc|--configs|--summary)
      [ $# -ge 2 ] || { echo "bench_minatar.sh: $1 needs a value" >&2; exit 2; } ;;
    *) echo "bench_minatar.sh: unknown argument '$1' (see the comment at the top of $0)" >&2; exit 2 ;;
  esac
  case $1 in
    --games) games=$2 ;;
    --algos) algos=$2 ;;
    --seeds) seeds=$2 ;;
    --max-seconds) max_seconds=$2 ;;
    --max-steps) max_steps=$2 ;;
    --out) out=$(path "$2") ;;
    --doc) doc=$(path "$2") ;;
    --configs) configs=$(path "$2") ;;
    --summary) summary=$2 ;;
  esac
  shift 2
done
for v in "$max_seconds" "$max_steps"; do
  [[ "$v" =~ ^[1-9][0-9]*$ ]] || { echo "bench_minatar.sh: '$v' is not a positive whole number (--max-seconds, --max-steps)" >&2; exit 2; }
done
[ -d "$(dirname "$doc")" ] || { echo "bench_minatar.sh: no folder for --doc '$doc'" >&2; exit 2; }
bin=${ASYNCRL_BIN:-build/asyncrl}
python=/usr/bin/python3
[ -x "$python" ] || python=python3
for g in ${games//,/ }; do
  for a in ${algos//,/ }; do
    [ -f "$configs/minatar_${g}_${a}.yaml" ] || { echo "bench_minatar.sh: no $configs/minatar_${g}_${a}.yaml (game '$g', algorithm '$a')" >&2; exit 2; }
  done
done
for s in ${seeds//,/ }; do
  [[ "$s" =~ ^[0-9]+$ ]] || { echo "bench_minatar.sh: seed '$s' is not a non-negative integer" >&2; exit 2; }
done
mkdir -p "$out"
records=$(dirname "$doc")/MINATAR_runs.jsonl
summary_files=()
if [ "$summary" = default ]; then
  # the repository's README and benchmarks page, when this is the repository's table
  [ "$doc" = docs/MINATAR_RESULTS.md ] && summary_files=(README.md docs/BENCHMARKS.md)
else
  for f in ${summary//,/ }; do summary_files+=("$(path "$f")"); done
fi
summary_args=()
for f in "${summary_files[@]}"; do
  grep -q '^<!-- minatar-summary:begin' "$f" 2>/dev/null ||
    { echo "bench_minatar.sh: --summary '$f' has no '<!-- minatar-summary:begin' line (or cannot be read)" >&2; exit 2; }
  summary_args+=(--summary-into "$f")
done
table() { "$python" scripts/minatar_table.py "$out" "$doc" --records "$records" --configs "$configs" "${summary_args[@]}" "$@"; }
# Ctrl-C or SIGTERM: the running trainer gets SIGINT (it checkpoints and stops), then the table
# is written and the script exits 130 without starting another run
interrupted=0 child=
on_signal() { interrupted=1; if [ -n "$child" ]; then kill -INT "$child" 2>/dev/null || true; fi; }
trap on_signal INT TERM
if [ "$table_only" = 0 ]; then
  table >/dev/null  # every finished run into the records first: nothing set aside below is lost from them
  echo "bench_minatar: games $games, algorithms $algos, seeds $seeds, $max_steps steps or $max_seconds s each -> $out ($(date -u +%FT%TZ), load $(cut -d' ' -f1-3 /proc/loadavg))"
  for s in ${seeds//,/ }; do
    for g in ${games//,/ }; do
      for a in ${algos//,/ }; do
        dir=$out/${g}_${a}_s$s
        if table --done "$g" "$a" "$s"; then
          echo "  $g $a seed $s: kept ($([ -f "$dir/summary.json" ] && echo "$dir" || echo "$records"))"
          continue
        fi
        sha=$(sha256sum "$configs/minatar_${g}_${a}.yaml" | cut -d' ' -f1)
        if [ -n "$(ls -A "$dir/checkpoints" 2>/dev/null)" ] && [ -f "$dir.sha256" ] && [ "$(cat "$dir.sha256")" = "$sha" ]; then
          # interrupted, of this config: on from its newest checkpoint (its config.yaml holds the
          # seed and the budgets)
          echo "  $g $a seed $s: resuming its checkpoint ($(date -u +%T))"
          nice -n 10 "$bin" resume "$dir" --quiet >>"$dir.log" 2>&1 &
        else
          if [ -f "$dir/shipped_config.sha256" ]; then
            # a run of an earlier version of the config: its record stays, its directory is set aside
            mv "$dir" "$dir.config-$(cut -c1-8 "$dir/shipped_config.sha256")-$(date -u +%Y%m%dT%H%M%S)"
          fi
          rm -rf "$dir"
          echo "$sha" >"$dir.sha256"  # before the run: a table written while it runs or ends knows its config
          echo "  $g $a seed $s: training ($(date -u +%T))"
          nice -n 10 "$bin" train "$configs/minatar_${g}_${a}.yaml" --seed "$s" \
            --max-steps "$max_steps" --max-seconds "$max_seconds" --set runtime.stop_on_target=false \
            --quiet --run-dir "$dir" >"$dir.log" 2>&1 &
        fi
        child=$!
        rc=0
        wait "$child" || rc=$?
        while kill -0 "$child" 2>/dev/null; do  # a signal came (wait returned early): the run checkpoints and ends
          rc=0
          wait "$child" || rc=$?
        done
        child=
        [ -d "$dir" ] && cp "$dir.sha256" "$dir/shipped_config.sha256"
        [ "$rc" = 0 ] || echo "  $g $a seed $s: exit $rc (see $dir.log)"
        table >/dev/null
        if [ "$interrupted" = 1 ]; then
          echo "bench_minatar: interrupted; $dir has the run's checkpoint, the table what finished" >&2
          table
          exit 130
        fi
      done
    done
  done
fi
table
# the curves of every run here in one figure beside the table (not fatal: no run yet, no matplotlib)
"$python" scripts/plot_minatar.py "$out" --dest "$(dirname "$doc")/minatar_curves.png" --configs "$configs" ||
  echo "bench_minatar: $(dirname "$doc")/minatar_curves.png not written (see the line above)"

#!/usr/bin/env bash
# Transfer benchmark (issue 24): from a solved LunarLander-v3 run (SOURCE, a run directory or
# checkpoint), trains the Gymnasium variants from scratch, from the source's torso and from
# its whole network, seeds interleaved, and LunarLanderContinuous-v3 from scratch and from the
# torso. Every run has the same env-step budget (stopping at mean100 >= 200) and keeps the
# shipped configs' learning-rate horizon (25M steps), so a budget does not change the schedule.
# Writes OUT/results.csv (one row per run, from its summary.json) and prints it.
#
#   scripts/bench_transfer.sh SOURCE [--seeds N] [--steps N] [--seconds S] [--out DIR] [--only TARGETS]
#
# TARGETS: comma-separated of wind, gravity5, continuous (default all three).
# ASYNCRL_BIN=path runs another asyncrl binary (default ./build/asyncrl). Runs are niced.
set -euo pipefail
cd "$(dirname "$0")/.."
usage="usage: $0 SOURCE [--seeds N] [--steps N] [--seconds S] [--out DIR] [--only wind,gravity5,continuous]"
[ $# -ge 1 ] || { echo "$usage" >&2; exit 2; }
source_run=$1; shift
seeds=3; steps=1500000; seconds=300; out=""; only="wind,gravity5,continuous"
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --only) only=$2; shift 2 ;;
    *) echo "$0: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -e "$source_run" ] || { echo "$0: source '$source_run' does not exist" >&2; exit 2; }
bin=${ASYNCRL_BIN:-build/asyncrl}
out=${out:-out/bench_transfer/$(date -u +%Y%m%d-%H%M%S)}
mkdir -p "$out"
results="$out/results.csv"
echo "target,init,seed,solved,solved_at_steps,solved_at_s,best_mean100,global_steps,wall_s,steps_per_s" >"$results"

# target name -> config and overrides
target_args() {
  case "$1" in
    wind) echo "configs/lunarlander_a3c.yaml --set env.enable_wind=true" ;;
    gravity5) echo "configs/lunarlander_a3c.yaml --set env.gravity=-5" ;;
    continuous) echo "configs/lunarlandercontinuous_a3c.yaml" ;;
    *) echo "$0: unknown target '$1'" >&2; exit 2 ;;
  esac
}
inits_of() { [ "$1" = continuous ] && echo "scratch torso" || echo "scratch torso all"; }

IFS=, read -r -a targets <<<"$only"
for ((seed = 0; seed < seeds; seed++)); do
  for target in "${targets[@]}"; do
    read -r -a args <<<"$(target_args "$target")"
    for init in $(inits_of "$target"); do
      run="$out/$target-$init-s$seed"
      transfer=()
      [ "$init" = scratch ] || transfer=(--init-from "$source_run" --set "model.init_layers=$init")
      echo "== $target $init seed $seed -> $run" >&2
      nice -n 10 "$bin" train "${args[@]}" "${transfer[@]}" --seed "$seed" --max-steps "$steps" \
        --max-seconds "$seconds" --set optim.lr_anneal_steps=25000000 --quiet --run-dir "$run" \
        >"$run.log" 2>&1 || echo "$0: $run exited with $?" >&2
      grep '^asyncrl: init' "$run.log" >&2 || true
      python3 - "$run/summary.json" "$target" "$init" "$seed" >>"$results" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1]))
f = lambda v: "" if v is None or v != v else v
print(",".join(str(x) for x in [sys.argv[2], sys.argv[3], sys.argv[4], str(s["solved"]).lower(),
      s["solved_at_steps"] if s["solved"] else "", f(s["solved_at_s"]) if s["solved"] else "",
      round(s["best_mean_return_100"], 1), s["global_steps"], round(s["wall_s"], 1), round(s["steps_per_s"])]))
EOF
      tail -1 "$results" >&2
    done
  done
done
column -s, -t <"$results"

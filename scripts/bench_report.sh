#!/usr/bin/env bash
# Peak memory and time of reading a long run back: `asyncrl report` and scripts/plot_run.py
# on synthetic run directories of N million episodes (issue 26).
#
#   scripts/bench_report.sh [MILLIONS...]        (default: 1 10 50)
#   scripts/bench_report.sh --make DIR ROWS      (only write one synthetic run, ROWS episodes)
#
# For each N it writes, under $BENCH_DIR (default /tmp/asyncrl-bench-report):
#   exact-N/   what the trainer writes now: episodes.csv (N rows, "all" episode logging),
#              metrics.csv with the interval_* columns (one row per second of wall time),
#              summary.json (with provenance keys) and config.yaml;
#   legacy-N/  a run from before the interval columns, killed before its summary: the
#              same episodes.csv (a hard link) and metrics.csv without interval_* columns,
#              no summary.json, so every figure has to come from streaming episodes.csv.
# and measures with /usr/bin/time -v, for each: `asyncrl report` without Python (the C++
# reading alone), plot_run.py alone, and `asyncrl report` as train runs it (both; the peak
# is that of the larger process). Env: ASYNCRL (default build/asyncrl), PYTHON (default
# /usr/bin/python3), KEEP=1 keeps the run directories (curves.png to look at).
#
# (mawk's %d stops at 2^31: counts that can pass it are printed with %.0f.)
# The episodes follow a made-up learning curve (mean return rising from 10 to 200, uniform
# noise of +-60% around it, length = return, 400,000 env steps/s); the interval p10/p50/p90
# are those of that noise (not sorted from the rows: mawk cannot sort), which is all a
# plot of them needs to look like a real one.
set -euo pipefail
cd "$(dirname "$0")/.."

make_run() {  # DIR ROWS
  local dir=$1 rows=$2
  mkdir -p "$dir"
  mawk -v N="$rows" -v dir="$dir" '
  # one metrics.csv row (and its legacy twin) for the interval that ends at wall time t
  function log_row(t, u,   row) {
    row = sprintf("%.6f,%.0f,%.0f,%d,%.6g,%.0f,%.6g,%.6g,%.6g,%.6g,%.6g,0,%d,%.4g,%d,0.41,0.18,0.2,0.09,0.05,0.04,0.02,0.01",
                  t, steps, int(steps / 20), i, sum100 / (i < 100 ? (i > 0 ? i : 1) : 100), steps - last_steps,
                  -0.1 + 0.05 * rand(), 5 + 20 * (1 - u) * rand(), 0.69 * (1 - 0.8 * u), 1 + rand(),
                  0.0007 * (1 - u), (steps - last_steps) / 20, 3 + rand(), 9)
    print row > ml
    if (n > 0) print row sprintf(",%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g", n, isum / n, imin, imax,
                                 im * 0.52, im, im * 1.48, isum / n) > me
    else print row ",0,nan,nan,nan,nan,nan,nan,nan" > me
    last_steps = steps
    n = 0; isum = 0; imin = 1e30; imax = -1e30
  }
  BEGIN {
    srand(7)
    ep = dir "/episodes.csv"; me = dir "/metrics.csv"; ml = dir "/metrics-legacy.csv"
    base = "wall_s,global_steps,updates,episodes,mean_return_100,steps_per_s,policy_loss,value_loss,entropy," \
           "grad_norm,lr,nonfinite_updates,updates_per_s,staleness_mean,staleness_p95,share_env,share_forward," \
           "share_backward,share_apply,share_sync,share_replay,share_wait,share_other"
    print "wall_s,global_steps,worker,return,length" > ep
    print base ",interval_episodes,interval_return_mean,interval_return_min,interval_return_max," \
          "interval_return_p10,interval_return_p50,interval_return_p90,interval_length_mean" > me
    print base > ml
    steps = 0; next_log = 1; last_steps = 0; sum100 = 0
    n = 0; isum = 0; imin = 1e30; imax = -1e30; im = 0
    for (i = 0; i < N; i++) {
      u = i / N
      m = 10 + 190 * (1 - exp(-3 * u))
      r = int(m * (1 + 1.2 * (rand() - 0.5)) + 0.5)
      if (r < 5) r = 5
      steps += r
      wall = steps / 400000.0
      # a log row for every second that ended before this episode did
      while (wall >= next_log) {
        log_row(next_log, u)
        next_log += 1
      }
      printf "%.6f,%.0f,%d,%d,%d\n", wall, steps, i % 16, r, r > ep
      if (i >= 100) sum100 -= ring[i % 100]
      ring[i % 100] = r; sum100 += r
      if (i >= 99 && sum100 / 100 > best) best = sum100 / 100
      n++; isum += r; if (r < imin) imin = r; if (r > imax) imax = r; im = m
    }
    log_row(wall, u)  # the interval the run ended in
    final = sum100 / (N < 100 ? N : 100)
    printf "{\n  \"solved\": false,\n  \"solved_at_s\": null,\n  \"solved_at_steps\": -1,\n" \
           "  \"final_mean_return_100\": %.6g,\n  \"best_mean_return_100\": %.6g,\n  \"target_return\": 1e9,\n" \
           "  \"global_steps\": %.0f,\n  \"episodes\": %d,\n  \"wall_s\": %.6f,\n  \"steps_per_s\": 400000,\n" \
           "  \"threads\": 16,\n  \"algo\": \"acer\",\n  \"env_id\": \"CartPole-v1\",\n" \
           "  \"stop_reason\": \"max_seconds\",\n  \"version\": \"0.1.0\",\n  \"git_commit\": \"synthetic\",\n" \
           "  \"git_dirty\": false,\n  \"compiler\": \"none (scripts/bench_report.sh)\",\n" \
           "  \"compiler_flags\": \"-O3\",\n  \"cpu_model\": \"synthetic run (scripts/bench_report.sh)\",\n" \
           "  \"nproc\": 16\n}\n", final, best, steps, N, wall > (dir "/summary.json")
  }'
  printf 'algo: acer\nenv:\n  id: CartPole-v1\nruntime:\n  threads: 16\n  target_return: 1e9\n' >"$dir/config.yaml"
}

if [[ ${1:-} == --make ]]; then
  make_run "$2" "$3"
  exit 0
fi

asyncrl=${ASYNCRL:-build/asyncrl}
python=${PYTHON:-/usr/bin/python3}
root=${BENCH_DIR:-/tmp/asyncrl-bench-report}
[[ -x $asyncrl ]] || { echo "bench_report.sh: no $asyncrl (build asyncrl_cli first)" >&2; exit 2; }
mkdir -p "$root"

# "peak RSS MiB, wall s" of a command (its exit code is not the point: report without
# Python exits 1 after writing report.md)
measure() {
  local log
  log=$(mktemp)
  /usr/bin/time -v "$@" >/dev/null 2>"$log" || true
  local kb wall
  kb=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$log")
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$log")
  rm -f "$log"
  # wall is m:ss.ss or h:mm:ss
  awk -v kb="$kb" -v w="$wall" 'BEGIN { n = split(w, p, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + p[i];
                                        printf "%7.1f MiB %7.1f s", kb / 1024, s }'
}

printf '%-10s %6s %9s | %-28s | %-28s | %-28s\n' run episodes "CSV MB" "asyncrl report (no Python)" \
  "plot_run.py" "asyncrl report (with plot)"
for m in "${@:-1 10 50}"; do
  for millions in $m; do
    rows=$((millions * 1000000))
    exact="$root/exact-${millions}M" legacy="$root/legacy-${millions}M"
    if [[ ! -s $exact/episodes.csv ]]; then
      rm -rf "$exact" "$legacy"
      make_run "$exact" "$rows"
      mkdir -p "$legacy"
      ln "$exact/episodes.csv" "$legacy/episodes.csv"
      mv "$exact/metrics-legacy.csv" "$legacy/metrics.csv"
      cp "$exact/config.yaml" "$legacy/"
    fi
    for dir in "$exact" "$legacy"; do
      mb=$(du -m --apparent-size "$dir/episodes.csv" | cut -f1)
      cpp=$(ASYNCRL_PYTHON=/nonexistent-python measure "$asyncrl" report "$dir")
      py=$(measure "$python" scripts/plot_run.py "$dir" --out "$dir/curves-alone.png")
      both=$(measure "$asyncrl" report "$dir")
      printf '%-10s %6sM %9s | %-28s | %-28s | %-28s\n' "$(basename "$dir")" "$millions" "$mb" "$cpp" "$py" "$both"
    done
    [[ ${KEEP:-0} == 1 ]] || rm -rf "$exact" "$legacy"
  done
done

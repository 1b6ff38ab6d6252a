#!/usr/bin/env bash
# One multi-process (MPI) test case for ctest (label mpi; CMakeLists.txt registers every case
# over both transports). Usage:
#   mpi_case.sh MPIRUN ASYNCRL PS_ARITH TRANSPORT CASE SCRATCH
# TRANSPORT: shm (--mca btl self,vader) or tcp (--mca btl tcp,self on loopback). Every
# mpirun has a hard timeout; exit 0: the case passed, else a line saying what failed.
set -u
mpirun_bin=$1 asyncrl=$2 ps_arith=$3 transport=$4 case=$5 scratch=$6
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# the test machine is small: several ranks share its cores
export OMPI_MCA_rmaps_base_oversubscribe=1
case $transport in
  shm) btl=(--mca btl self,vader) ;;
  tcp) btl=(--mca btl tcp,self --mca btl_tcp_if_include lo --mca oob_tcp_if_include lo) ;;
  *) echo "unknown transport $transport"; exit 2 ;;
esac
src=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$scratch"
mkdir -p "$scratch"
log=$scratch/log.txt

fail() {
  echo "FAIL ($transport $case): $*"
  echo "---- log ----"
  tail -40 "$log"
  exit 1
}
# run NP [timeout] ARGS...: mpirun with this case's transport, output in $log, status in $rc
run() {
  local np=$1 limit=$2
  shift 2
  timeout -k 5 "$limit" "$mpirun_bin" -np "$np" "${btl[@]}" "$@" >>"$log" 2>&1
  rc=$?
}
json() {  # json FILE KEY
  python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"
}

case $case in
  ps_arith_np2 | ps_arith_np3)
    np=${case#ps_arith_np}
    run "$np" 60 "$ps_arith"
    [ "$rc" -eq 0 ] || fail "ps_arith exit $rc"
    grep -q "global parameters equal the reference" "$log" || fail "no equality line"
    cat "$log"
    ;;
  a3c_solve_np2)
    # CartPole A3C solved by 2 ranks x 8 threads
    run 2 150 "$asyncrl" train "$src/configs/cartpole_a3c.yaml" --threads 8 --seed 1 --max-seconds 100 --plain \
      --run-dir "$scratch/run"
    [ "$rc" -eq 0 ] || fail "exit $rc"
    [ "$(json "$scratch/run/summary.json" solved)" = True ] || fail "not solved"
    [ "$(json "$scratch/run/summary.json" ranks)" = 2 ] || fail "summary.json ranks"
    head -1 "$scratch/run/episodes.csv" | grep -q ',rank$' || fail "episodes.csv has no rank column"
    # both ranks' episodes are in the one episodes.csv
    awk -F, 'NR > 1 { seen[$6] = 1 } END { exit !(seen[0] && seen[1]) }' "$scratch/run/episodes.csv" ||
      fail "episodes.csv lacks a rank's episodes"
    [ ! -e "$scratch/run/rank1" ] || fail "rank 1 wrote into the run directory"
    grep -m1 "solved:" "$log"
    ;;
  dqn_solve_np2)
    # DQN CartPole, 2 ranks x 1 thread: the two replays learn one Q-network (twice the config's
    # 200k steps: across ranks the run is not deterministic, and one of five full ctest runs here
    # peaked at mean100 456 by 200k, 2026-12-24)
    run 2 170 "$asyncrl" train "$src/configs/cartpole_dqn.yaml" --threads 1 --seed 0 --max-seconds 150 --max-steps 400000 --plain \
      --run-dir "$scratch/run"
    [ "$rc" -eq 0 ] || fail "exit $rc"
    [ "$(json "$scratch/run/summary.json" solved)" = True ] || fail "not solved"
    grep -m1 "solved:" "$log"
    ;;
  acer_solve_np2)
    # ACER CartPole, 2 ranks x 8 threads. Across ranks the run is not deterministic, and on a
    # loaded machine 1 of 3 runs of seed 0 reached mean100 386 within a second and then diverged
    # (gradient norms 6e2 -> 3e7 in 4 s, the policy collapsing onto one action; 2026-12-25, a
    # 16-thread training run beside it): so two tries of 70 s, seeds 0 and 1, and the case
    # fails only when neither solves (a solved try takes 10-25 s here)
    solved=
    for seed in 0 1; do
      rm -rf "$scratch/run"
      run 2 78 "$asyncrl" train "$src/configs/cartpole_acer.yaml" --threads 8 --seed "$seed" --max-seconds 70 --plain \
        --run-dir "$scratch/run"
      [ "$rc" -eq 0 ] || fail "exit $rc (seed $seed)"
      if [ "$(json "$scratch/run/summary.json" solved)" = True ]; then solved=$seed; break; fi
      echo "seed $seed: not solved in 70 s" >>"$log"
    done
    [ -n "$solved" ] || fail "not solved (seeds 0 and 1)"
    grep -m1 "solved:" "$log"
    ;;
  resume_np2_np3)
    # 2 ranks, stopped by SIGTERM to the launcher (scripts/mpirun.sh): one checkpoint of the
    # whole job, exit 130; resumed with 2 ranks, then with 3 (workers 8..11 start fresh)
    # no `timeout` around the launcher: timeout signals its whole process group, mpirun
    # included, and a SIGTERM straight to mpirun is what the launcher is there to avoid;
    # a watchdog of our own instead
    "$src/scripts/mpirun.sh" -np 2 "${btl[@]}" "$asyncrl" train "$src/configs/cartpole_a3c.yaml" \
      --threads 4 --target-return 1e9 --max-seconds 40 --quiet --run-dir "$scratch/run" >>"$log" 2>&1 &
    pid=$!
    (sleep 90 && kill -KILL "$pid" 2>/dev/null) &
    watchdog=$!
    for _ in $(seq 1 100); do
      [ -s "$scratch/run/metrics.csv" ] && [ "$(wc -l <"$scratch/run/metrics.csv")" -ge 3 ] && break
      sleep 0.2
    done
    kill -TERM "$pid"
    wait "$pid"
    rc=$?
    pkill -P "$watchdog" sleep 2>/dev/null; kill "$watchdog" 2>/dev/null  # and its sleep, which holds ctest's pipe
    [ "$rc" -eq 130 ] || fail "SIGTERM: exit $rc, expected 130"
    [ "$(json "$scratch/run/summary.json" stop_reason)" = signal ] || fail "stop_reason"
    "$asyncrl" inspect "$scratch/run" >"$scratch/inspect1.txt" || fail "checkpoint after SIGTERM does not load"
    grep -q "threads: 8" "$scratch/inspect1.txt" || fail "checkpoint does not hold 2 x 4 workers"
    steps1=$(json "$scratch/run/summary.json" global_steps)
    run 2 60 "$asyncrl" resume "$scratch/run" --max-steps $((steps1 + 200000)) --quiet
    [ "$rc" -eq 0 ] || fail "resume with 2 ranks: exit $rc"
    steps2=$(json "$scratch/run/summary.json" global_steps)
    [ "$steps2" -gt "$steps1" ] || fail "resume did not continue ($steps1 -> $steps2)"
    run 3 60 "$asyncrl" resume "$scratch/run" --max-steps $((steps2 + 200000)) --quiet
    [ "$rc" -eq 0 ] || fail "resume with 3 ranks: exit $rc"
    grep -q "workers 8..11 start fresh" "$log" || fail "no re-deal note"
    [ "$(json "$scratch/run/summary.json" ranks)" = 3 ] || fail "summary ranks after resume with 3"
    "$asyncrl" inspect "$scratch/run" | grep -q "threads: 12" || fail "checkpoint of 3 x 4 workers"
    echo "resume: $steps1 -> $steps2 -> $(json "$scratch/run/summary.json" global_steps) steps"
    ;;
  kill_rank)
    # SIGKILL on rank 1: the job ends within 30 s, non-zero, naming rank 1; the newest
    # checkpoint loads and the job resumes from it
    run_start=$(date +%s.%N)
    timeout -k 5 90 "$mpirun_bin" -np 2 "${btl[@]}" "$asyncrl" train "$src/configs/cartpole_a3c.yaml" \
      --threads 4 --target-return 1e9 --max-seconds 60 --quiet --set checkpoint.every_seconds=1 \
      --run-dir "$scratch/run" >>"$log" 2>&1 &
    pid=$!
    for _ in $(seq 1 150); do
      [ -s "$scratch/run/checkpoints/latest" ] && break
      sleep 0.2
    done
    [ -s "$scratch/run/checkpoints/latest" ] || fail "no checkpoint within 30 s"
    victim=""
    launcher=$(pgrep -P "$pid" -x mpirun)
    for p in $(pgrep -P "$launcher"); do
      if tr '\0' '\n' <"/proc/$p/environ" 2>/dev/null | grep -qx OMPI_COMM_WORLD_RANK=1; then victim=$p; fi
    done
    [ -n "$victim" ] || fail "rank 1 not found among mpirun's children"
    killed_at=$(date +%s.%N)
    kill -KILL "$victim"
    wait "$pid"
    rc=$?
    ended=$(python3 -c "import sys; print(round(float(sys.argv[1]) - float(sys.argv[2]), 1))" "$(date +%s.%N)" "$killed_at")
    [ "$rc" -ne 0 ] || fail "exit 0 after a rank was killed"
    python3 -c "import sys; sys.exit(float(sys.argv[1]) > 30)" "$ended" || fail "the job took $ended s to end"
    grep -q "rank 1" "$log" || fail "no message naming rank 1"
    "$asyncrl" inspect "$scratch/run" >"$scratch/inspect.txt" || fail "the newest checkpoint does not load"
    ckpt_steps=$(sed -n 's/^global_steps: //p' "$scratch/inspect.txt")
    run 2 60 "$asyncrl" resume "$scratch/run" --max-steps $((ckpt_steps + 200000)) --quiet
    [ "$rc" -eq 0 ] || fail "resume after the kill: exit $rc"
    [ "$(json "$scratch/run/summary.json" stop_reason)" = max_steps ] || fail "resumed run did not reach max_steps"
    echo "kill_rank: job ended $ended s after SIGKILL on rank 1 (exit non-zero), resumed from $(head -1 "$scratch/run/checkpoints/latest" 2>/dev/null)"
    grep -m1 "rank 1" "$log"
    ;;
  mismatch)
    # rank 1 with another config: a clear message at start, exit non-zero, nothing trained
    timeout -k 5 60 "$mpirun_bin" "${btl[@]}" -np 1 "$asyncrl" train "$src/configs/cartpole_a3c.yaml" --threads 2 \
      --max-seconds 5 --quiet --run-dir "$scratch/run" : -np 1 "$asyncrl" train "$src/configs/cartpole_a3c.yaml" \
      --threads 2 --max-seconds 5 --quiet --run-dir "$scratch/run" --set a3c.gamma=0.98 >>"$log" 2>&1
    rc=$?
    [ "$rc" -ne 0 ] || fail "exit 0 with different configs"
    grep -q "rank 1 started with a different config" "$log" || fail "no message naming rank 1's config"
    [ ! -e "$scratch/run/summary.json" ] || fail "a run happened"
    grep -m1 "different config" "$log"
    ;;
  scale_ranks)
    # asyncrl scale --ranks: 1 rank x 2 threads against 2 ranks x 1 thread (the same 2 workers)
    timeout -k 5 120 "$asyncrl" scale "$src/configs/cartpole_a3c.yaml" --ranks 1,2 --threads 2 --split-threads \
      --seconds 3 --mpirun "$mpirun_bin" --mpi-args "${btl[*]}" --out "$scratch/scale" >>"$log" 2>&1
    rc=$?
    [ "$rc" -eq 0 ] || fail "scale --ranks: exit $rc"
    csv=$scratch/scale/scale.csv
    head -1 "$csv" | grep -q "axis=ranks" || fail "scale.csv's first line does not say axis=ranks"
    python3 - "$csv" <<'PY' || fail "scale.csv rows"
import csv, sys
rows = list(csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#")))
assert [r["ranks"] for r in rows] == ["1", "2"], [r["ranks"] for r in rows]
assert [r["threads"] for r in rows] == ["2", "1"], [r["threads"] for r in rows]
assert all(r["total_workers"] == "2" for r in rows)
assert all(float(r["steps_per_s"]) > 1000 for r in rows), [r["steps_per_s"] for r in rows]
# the 2-rank run exchanged parameters; the 1-rank run did not use MPI at all
assert int(rows[1]["bytes_exchanged"]) > 0 and int(rows[0]["bytes_exchanged"]) == 0
# the job's CPU, measured over every rank: finite, and at most what 2 cores allow
for r in rows:
    cpu, wall = float(r["process_cpu_s"]), float(r["cpu_wall_s"])
    assert 0 < cpu <= 2.05 * wall, (cpu, wall)
    assert float(r["steps_per_cpu_s"]) > 0
PY
    grep -q "^| ranks x threads" "$scratch/scale/scale.md" || fail "scale.md has no ranks table"
    grep -q "^| 2 x 1 |" "$scratch/scale/scale.md" || fail "scale.md has no 2 x 1 row"
    [ -s "$scratch/scale/scale.png" ] || fail "no scale.png"
    # bad input: one line, exit 2, nothing created
    "$asyncrl" scale "$src/configs/cartpole_a3c.yaml" --ranks 1,2 --threads 3 --split-threads \
      --out "$scratch/bad1" >>"$log" 2>&1
    rc=$?
    [ "$rc" -eq 2 ] || fail "--threads 3 --split-threads over 2 ranks: exit $rc, expected 2"
    grep -q "cannot be dealt over 2 ranks" "$log" || fail "no message for the uneven split"
    "$asyncrl" scale "$src/configs/cartpole_a3c.yaml" --ranks 2 --threads 1 --mpirun /nonexistent/mpirun \
      --out "$scratch/bad2" >>"$log" 2>&1
    rc=$?
    [ "$rc" -eq 2 ] || fail "a missing mpirun: exit $rc, expected 2"
    grep -q "cannot find '/nonexistent/mpirun'" "$log" || fail "no message naming the missing mpirun"
    [ ! -e "$scratch/bad1" ] && [ ! -e "$scratch/bad2" ] || fail "bad input created an output folder"
    # Ctrl-C during a 2-rank run: forwarded as SIGUSR1, the ranks checkpoint, the study exits 130
    "$asyncrl" scale "$src/configs/cartpole_a3c.yaml" --ranks 2 --threads 1 --seconds 60 --mpirun "$mpirun_bin" \
      --mpi-args "${btl[*]}" --out "$scratch/int" >>"$log" 2>&1 &
    pid=$!
    for _ in $(seq 1 100); do [ -e "$scratch/int/ranks2x1-seed0/metrics.csv" ] && break; sleep 0.2; done
    sleep 2
    kill -INT "$pid"
    t0=$(date +%s)
    wait "$pid"
    rc=$?
    [ "$rc" -eq 130 ] || fail "scale interrupted: exit $rc, expected 130"
    [ $(($(date +%s) - t0)) -le 30 ] || fail "scale took more than 30 s to stop"
    [ "$(json "$scratch/int/ranks2x1-seed0/summary.json" stop_reason)" = signal ] || fail "the run did not stop by the signal"
    ls "$scratch/int/ranks2x1-seed0/checkpoints/"ckpt-*.bin >/dev/null 2>&1 || fail "no checkpoint after the signal"
    grep -m2 "ranks 2 x 1" "$scratch/int/scale.md" "$log" | head -2
    ;;
  *)
    echo "unknown case $case"
    exit 2
    ;;
esac
echo "PASS ($transport $case)"

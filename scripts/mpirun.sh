#!/usr/bin/env bash
# mpirun for asyncrl jobs of several ranks, so that Ctrl-C / SIGTERM checkpoints every rank and
# the job exits 130 (docs/DISTRIBUTED.md, "Stopping a job"):
#
#   scripts/mpirun.sh -np 2 --oversubscribe build/asyncrl train configs/cartpole_a3c.yaml
#
# OpenMPI's mpirun does not forward SIGINT or SIGTERM: it ends the job itself (SIGTERM to the
# ranks, SIGKILL soon after) and exits 1. It does forward SIGUSR1, which asyncrl ranks treat
# like SIGTERM (a consistent checkpoint of the whole job, then exit 130). This wrapper turns
# its own SIGINT/SIGTERM into a SIGUSR1 to mpirun and exits with mpirun's status.
set -u
mpirun "$@" &
pid=$!
forward() { kill -USR1 "$pid" 2>/dev/null; }
trap forward INT TERM
while true; do
  wait "$pid"
  rc=$?
  # wait returns early (> 128) when a trapped signal arrives; mpirun is still running then
  if kill -0 "$pid" 2>/dev/null; then continue; fi
  exit "$rc"
done

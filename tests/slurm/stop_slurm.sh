#!/usr/bin/env bash
# Stops what start_slurm.sh started (by the pids it recorded).
D=${SLURM_TEST_DIR:-/tmp/silo-slurm}
for p in slurmd slurmctld munged; do
  f="$D/run/$p.pid"
  if [ -f "$f" ]; then
    pid=$(cat "$f")
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
    rm -f "$f"
  fi
done

#!/usr/bin/env bash
# Issue 9 on the GPU machine: `silo campaign run --backend cuda` of configs/paper-slice.json for
# at most SLICE_SECONDS (default 480), then SIGTERM (every run checkpoints and its task goes
# back to pending). Brings back, in $OUT/paper-slice.tar.gz: the database, every task's
# result.json / config / log / progress / coarse-grained fields, the batch logs (no run.h5 or
# checkpoints: they do not fit the machine's 64 MB return limit at N = 10000).
set -u
export LD_LIBRARY_PATH=$PWD/.device/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
OUT=${OUT:-/tmp/silo-device-out}
mkdir -p "$OUT"
DIR=/tmp/paper-slice
SILO=$PWD/.device/bin/silo
if [ -f .device/paper-slice.tar.gz ]; then
  mkdir -p /tmp && tar xzf .device/paper-slice.tar.gz -C /tmp
  for f in .device/fill-*.ckpt; do  # the fills' final states, brought back by an earlier call
    [ -f "$f" ] || continue
    id=$(basename "$f" .ckpt); id=${id#fill-}
    cp "$f" "$DIR/tasks/$id/run/final_state.ckpt"
  done
else
  "$SILO" campaign init configs/paper-slice.json --dir "$DIR"
fi
start=$(date +%s)
timeout -s TERM -k 120 "${SLICE_SECONDS:-480}" "$SILO" campaign run "$DIR" --backend cuda --progress lines 2>&1 | tee "$OUT/campaign_run.log" | tail -60
echo "campaign run rc=${PIPESTATUS[0]} after $(( $(date +%s) - start )) s"
"$SILO" campaign status "$DIR" 2>&1 | tee "$OUT/campaign_status.txt"
# The fills' final states (12 MB each at N = 10000): a later call can start the discharges from them.
for f in "$DIR"/tasks/*/run/final_state.ckpt; do
  [ -f "$f" ] || continue
  id=$(basename "$(dirname "$(dirname "$f")")")
  grep -q '"protocol": *"fill"' "$DIR/tasks/$id/task.json" && cp "$f" "$OUT/fill-$id.ckpt"
done
(cd /tmp && tar czf "$OUT/paper-slice.tar.gz" --exclude='run.h5' --exclude='checkpoints' --exclude='*.ckpt' --exclude='lock' paper-slice)
ls -la "$OUT"

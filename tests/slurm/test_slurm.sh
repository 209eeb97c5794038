#!/usr/bin/env bash
# Slurm scale-out tests (issue 7, docs/slurm.md).  usage: test_slurm.sh SILO CASE
#   dry_run      --dry-run prints the scripts, writes and submits nothing (no Slurm needed)
#   split        --max-array-size splits the arrays and puts %K in --array (no Slurm needed)
#   bad_options  bad options exit 2 with a clear message (no Slurm needed)
#   end_to_end   a real single-node Slurm (start_slurm.sh): submit the tiny campaign, cancel the
#                discharges' array, sync (lost), submit again, sync: results equal a local run
#   kill         a real Slurm: scancel one running element, SIGKILL another's simulate; both lost,
#                resubmitted, resumed from checkpoints; results (and attempts) equal a local run
#   batched      --runs-per-element 2: both discharges in one element, one `simulate --batch`;
#                the element cancelled mid-run, both lost, resubmitted, resumed together as a
#                batch; results equal a local run one by one
set -euo pipefail
SILO=$(realpath "$1"); CASE=$2
HERE=$(cd "$(dirname "$0")" && pwd)
T=$(mktemp -d /tmp/silo-slurm-test.XXXXXX)
cleanup() { [ -n "${SILO_KEEP_TEST_DIRS:-}" ] || rm -rf "$T"; }
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
init() { "$SILO" campaign init "$HERE/tiny_campaign.json" --dir "$1" >/dev/null; }
# Waits (at most $1 s) until Slurm's queue is empty.
wait_for_empty_queue() { for _ in $(seq 1 "$1"); do [ -z "$(squeue -h)" ] && return 0; sleep 1; done; }
# The per-task results of a campaign, for comparing a Slurm campaign with a local run.
results_of() { sqlite3 "$1/campaign.db" "SELECT t.id, t.attempts, r.q_kg_s, r.q_err_kg_s, r.exits, r.window_begin,
               r.window_end FROM tasks t JOIN results r ON r.task_id = t.id ORDER BY t.id"; }
# A single-node Slurm of the test's own (start_slurm.sh), stopped at exit; exit 77 (skip) where
# none can be started.
start_test_slurm() {
  local env_line rc
  env_line=$("$HERE/start_slurm.sh") || { rc=$?; [ $rc = 77 ] && { echo "SKIP: no Slurm"; exit 77; }; exit $rc; }
  eval "$env_line"
  trap '"$HERE/stop_slurm.sh"; cleanup' EXIT
}
# The Slurm element (JOB_INDEX) that ran task $1 of campaign $T/c, from the elements' logs.
element_of() { grep -ho "task $1 .* as slurm:[0-9]*_[0-9]*" "$T"/c/slurm/logs/*.out | sed 's/.*as slurm://'; }
# Submits $T/c again (options "$@" after the first two), waits and syncs: all 3 tasks done, each
# of ids[] resumed (its simulate.log matches $2), and the results those of a local one-by-one
# run of the campaign file $1.
resubmit_and_compare_with_local() {
  local cfg=$1 resumed=$2; shift 2
  "$SILO" campaign submit "$T/c" --scheduler slurm --time 10:00 "$@"
  wait_for_empty_queue 300
  "$SILO" campaign sync "$T/c" | tee "$T/sync2"
  grep -q 'campaign: 3/3 done' "$T/sync2" || fail "not all done"
  for id in "${ids[@]}"; do
    grep -q "$resumed" "$T/c/tasks/$id/simulate.log" || fail "$id did not resume ('$resumed' not in its log)"
  done
  "$SILO" campaign init "$cfg" --dir "$T/local" >/dev/null
  "$SILO" campaign run "$T/local" --workers 1 --threads 1 --batch-size 1 --progress none
  [ "$(results_of "$T/c")" = "$(results_of "$T/local")" ] ||
    { results_of "$T/c"; results_of "$T/local"; fail "Slurm results differ from the local run"; }
}
# Runs silo expecting exit 2 and a message matching $1.
expect_bad() {
  local pattern=$1; shift
  set +e; out=$("$SILO" "$@" 2>&1); rc=$?; set -e
  [ "$rc" = 2 ] || fail "'$*' exited $rc, not 2: $out"
  grep -qE -- "$pattern" <<<"$out" || fail "'$*': message '$out' does not match '$pattern'"
}

case $CASE in
dry_run)
  init "$T/c"
  # No sbatch on PATH: a dry run must not need it.
  out=$(PATH=/usr/bin/nonexistent "$SILO" campaign submit "$T/c" --scheduler slurm --dry-run --partition gpu \
        --account proj1 --time 1:00:00 --cpus-per-task 4 --max-running 3)
  grep -q '^#!/bin/bash' <<<"$out" || fail "no script printed"
  grep -q '^#SBATCH --array=0-0%3$' <<<"$out" || fail "fill array line: $out"
  grep -q '^#SBATCH --array=0-1%3$' <<<"$out" || fail "discharge array line"
  grep -q '^#SBATCH --partition=gpu$' <<<"$out" || fail "partition"
  grep -q '^#SBATCH --account=proj1$' <<<"$out" || fail "account"
  grep -q '^#SBATCH --time=1:00:00$' <<<"$out" || fail "time"
  grep -q '^#SBATCH --cpus-per-task=4$' <<<"$out" || fail "cpus"
  grep -q 'dependency=afterany' <<<"$out" || fail "dependency of the discharges"
  grep -q 'campaign worker' <<<"$out" || fail "worker command"
  [ ! -e "$T/c/slurm" ] || fail "dry run wrote $T/c/slurm"
  ;;
split)
  init "$T/c"
  out=$("$SILO" campaign submit "$T/c" --scheduler slurm --dry-run --max-array-size 1 --max-running 1)
  [ "$(grep -c '^#!/bin/bash' <<<"$out")" = 3 ] || fail "expected 3 arrays: $out"
  [ "$(grep -c '^#SBATCH --array=0-0%1$' <<<"$out")" = 3 ] || fail "array lines"
  ;;
bad_options)
  init "$T/c"
  expect_bad 'unknown scheduler' campaign submit "$T/c" --scheduler pbs --dry-run
  expect_bad 'scheduler' campaign submit "$T/c" --dry-run
  expect_bad "time limit" campaign submit "$T/c" --scheduler slurm --time 1h --dry-run
  expect_bad "partition" campaign submit "$T/c" --scheduler slurm --partition 'a;rm -rf /' --dry-run
  expect_bad "account" campaign submit "$T/c" --scheduler slurm --account 'a b' --dry-run
  expect_bad "cpus-per-task" campaign submit "$T/c" --scheduler slurm --cpus-per-task 0 --dry-run
  expect_bad "gpus-per-task" campaign submit "$T/c" --scheduler slurm --gpus-per-task -1 --dry-run
  expect_bad "runs-per-element" campaign submit "$T/c" --scheduler slurm --runs-per-element -3 --dry-run
  expect_bad "max-running" campaign submit "$T/c" --scheduler slurm --max-running -2 --dry-run
  expect_bad "max-running" campaign submit "$T/c" --scheduler slurm --max-running x --dry-run
  expect_bad "no campaign" campaign submit "$T/none" --scheduler slurm --dry-run
  expect_bad "no campaign" campaign sync "$T/none"
  expect_bad "index" campaign worker "$T/c" --index -1
  expect_bad "manifest" campaign worker "$T/c" --index 0 --manifest "$T/nope.json"
  ;;
end_to_end)
  export SLURM_TEST_DIR=$T/slurm
  start_test_slurm
  init "$T/local"; "$SILO" campaign run "$T/local" --workers 1 --threads 1 --progress none
  init "$T/c"
  out=$("$SILO" campaign submit "$T/c" --scheduler slurm --time 10:00); echo "$out"
  djob=$(sed -n 's/^submitted job \([0-9]*\): 2 discharges.*/\1/p' <<<"$out")
  [ -n "$djob" ] || fail "no discharge job in: $out"
  scancel "$djob"   # lost elements (CANCELLED, or gone from the queue)
  wait_for_empty_queue 120
  "$SILO" campaign sync "$T/c" | tee "$T/sync1"
  grep -q '^sync: 1 done' "$T/sync1" || fail "the fill was not ingested"
  # The discharges were cancelled before running (they wait for the fill): lost, unless one ran.
  grep -qE ' [0-9]+ lost' "$T/sync1"
  "$SILO" campaign submit "$T/c" --scheduler slurm --time 10:00
  wait_for_empty_queue 120
  "$SILO" campaign sync "$T/c" | tee "$T/sync2"
  grep -q 'campaign: 3/3 done' "$T/sync2" || fail "not all done"
  q() { sqlite3 "$1/campaign.db" "SELECT t.id, r.q_kg_s, r.q_err_kg_s, r.exits, r.window_begin, r.window_end, r.classification
        FROM tasks t JOIN results r ON r.task_id = t.id ORDER BY t.id"; }
  [ "$(q "$T/c")" = "$(q "$T/local")" ] || { q "$T/c"; q "$T/local"; fail "Slurm results differ from the local run"; }
  n=$(sqlite3 "$T/c/campaign.db" "SELECT COUNT(*) FROM events WHERE kind = 'slurm_submitted'")
  [ "$n" -ge 3 ] || fail "submissions not logged ($n)"
  out=$("$SILO" campaign submit "$T/c" --scheduler slurm); grep -q '^nothing to submit' <<<"$out" || fail "resubmitted: $out"
  ;;
kill)
  # A running element cancelled (scancel) and another's simulate process killed (SIGKILL), each
  # once it has written a checkpoint: sync finds both lost, the resubmitted tasks resume from
  # their checkpoints, and the results equal a local run; nothing is done twice.
  export SLURM_TEST_DIR=$T/slurm
  start_test_slurm
  cfg=$HERE/kill_campaign.json
  "$SILO" campaign init "$cfg" --dir "$T/c" >/dev/null
  "$SILO" campaign submit "$T/c" --scheduler slurm --time 10:00
  mapfile -t ids < <(sqlite3 "$T/c/campaign.db" "SELECT id FROM tasks WHERE kind = 'discharge' ORDER BY id")
  [ ${#ids[@]} = 2 ] || fail "expected 2 discharges"
  # Waits until the task has a checkpoint, prints its element (JOB_INDEX).
  running_element() {
    local dir=$T/c/tasks/$1
    for _ in $(seq 1 600); do
      if ls "$dir"/run/checkpoints/*.ckpt >/dev/null 2>&1; then
        element_of "$1"
        return 0
      fi
      sleep 0.1
    done
    fail "task $1 never checkpointed"
  }
  e0=$(running_element "${ids[0]}"); [ -n "$e0" ] || fail "no element for ${ids[0]}"
  # campaign status shows what Slurm says of the elements.
  "$SILO" campaign status "$T/c" | tee "$T/status1"
  grep -q '^Slurm (' "$T/status1" || fail "status shows no Slurm section"
  grep -q "^  ${e0}  task ${ids[0]}" "$T/status1" || fail "status does not list $e0 as running"
  scancel "$e0"
  running_element "${ids[1]}" >/dev/null
  pid=""
  for p in /proc/[0-9]*; do
    if grep -qa "${ids[1]}/task.json" "$p/cmdline" 2>/dev/null && grep -qa simulate "$p/cmdline" 2>/dev/null; then
      pid=${p#/proc/}
    fi
  done
  [ -n "$pid" ] || fail "no simulate process of ${ids[1]}"
  kill -9 "$pid"
  wait_for_empty_queue 300
  "$SILO" campaign sync "$T/c" | tee "$T/sync1"
  grep -q ' 2 lost' "$T/sync1" || fail "both elements should be lost"
  grep -q 'CANCELLED' "$T/sync1" || fail "the cancelled element"
  grep -q 'FAILED' "$T/sync1" || fail "the killed element"
  resubmit_and_compare_with_local "$cfg" ', resuming: '
  ;;
batched)
  export SLURM_TEST_DIR=$T/slurm
  cfg=$HERE/kill_campaign.json
  "$SILO" campaign init "$cfg" --dir "$T/c" >/dev/null
  out=$("$SILO" campaign submit "$T/c" --scheduler slurm --dry-run --runs-per-element 2)
  grep -q '^# silo campaign slurm-kill: 2 discharges in 1 element (2 runs batched per element)' <<<"$out" || fail "dry run: $out"
  [ "$(grep -c '^#SBATCH --array=0-0$' <<<"$out")" = 2 ] || fail "one element per array expected: $out"
  start_test_slurm
  "$SILO" campaign submit "$T/c" --scheduler slurm --time 10:00 --runs-per-element 2
  mapfile -t ids < <(sqlite3 "$T/c/campaign.db" "SELECT id FROM tasks WHERE kind = 'discharge' ORDER BY id")
  [ ${#ids[@]} = 2 ] || fail "expected 2 discharges"
  for _ in $(seq 1 600); do
    ls "$T/c/tasks/${ids[0]}"/run/checkpoints/*.ckpt "$T/c/tasks/${ids[1]}"/run/checkpoints/*.ckpt >/dev/null 2>&1 && break
    sleep 0.1
  done
  ls "$T/c/tasks/${ids[1]}"/run/checkpoints/*.ckpt >/dev/null 2>&1 || fail "the batch never checkpointed"
  for id in "${ids[@]}"; do
    grep -q 'in a batch of 2' "$T/c/tasks/$id/simulate.log" || fail "$id did not run in a batch"
  done
  e=$(element_of "${ids[0]}")
  e1=$(element_of "${ids[1]}")
  [ -n "$e" ] && [ "$e" = "$e1" ] || fail "the discharges ran in elements '$e' and '$e1', not one"
  scancel "$e"
  wait_for_empty_queue 300
  "$SILO" campaign sync "$T/c" | tee "$T/sync1"
  grep -q ' 2 lost' "$T/sync1" || fail "both runs of the cancelled element should be lost"
  resubmit_and_compare_with_local "$cfg" 'in a batch of 2, resuming' --runs-per-element 2
  ;;
*) fail "unknown case $CASE" ;;
esac
echo "ok: $CASE"

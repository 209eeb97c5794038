# Helpers for the rows of cases.txt (sourced by test_hostile.sh, which sets SILO, W and IO).
# They write the inputs they make into gen/, which the before/after comparison leaves out.

# Files that no command may touch: a victim run directory beside the target and the inputs.
bystanders() {
    mkdir -p victim in gen
    echo '{"name": "victim"}' > victim/config.json
    echo 'not an HDF5 file, but nobody may overwrite it' > victim/run.h5
    echo 'notes of the user' > in/notes.txt
}

# A small valid fill (60 spheres, 1 s) with extra top-level JSON members: small_fill '"seed": 3'.
small_fill() {
    echo "{\"name\": \"${NAME:-small}\", \"protocol\": \"fill\", \"seed\": 2${1:+, $1},
 \"particles\": {\"shape\": \"sphere\", \"diameter\": 0.0099, \"count\": 60},
 \"silo\": {\"diameter\": 0.05},
 \"time\": {\"dt\": 1e-5, \"max_time\": 1.0, \"snapshot_interval\": ${SNAPSHOTS:-0}}}"
}

# sim JSON [OPTION...]: the config as gen/c.json, run into out/.
sim() {
    printf '%s\n' "$1" > gen/c.json
    shift
    "$SILO" simulate gen/c.json --out out --quiet --threads 1 "$@"
}

# sim_raw TEXT: like sim, the text written as it is (bytes that are not JSON, say).
sim_raw() {
    printf "$1" > gen/c.json
    "$SILO" simulate gen/c.json --out out --quiet --threads 1
}

# Two runs of one batch named $1 and $2, into out/<name>.
sim_two() {
    NAME=$1 small_fill > gen/a.json
    NAME=$2 small_fill > gen/b.json
    "$SILO" simulate gen/a.json gen/b.json --out out --quiet --threads 1
}

# The fill the discharge and cg rows start from (fill/, with snapshots for cg).
make_fill() {
    SNAPSHOTS=0.1 small_fill > gen/fill.json
    "$SILO" simulate gen/fill.json --out fill --quiet --threads 1 > /dev/null
}

# A discharge of make_fill's packing; $1 = the silo object.
discharge() {
    printf '%s\n' "{\"name\": \"d\", \"protocol\": \"discharge\", \"seed\": 2,
 \"particles\": {\"shape\": \"sphere\", \"diameter\": 0.0099, \"count\": 60},
 \"silo\": $1, \"time\": {\"dt\": 1e-5, \"max_time\": 0.05, \"snapshot_interval\": 0},
 \"discharge\": {\"initial_state\": \"../fill/final_state.ckpt\"}}" > gen/d.json
    "$SILO" simulate gen/d.json --out out --quiet --threads 1
}

# A small valid campaign file; $1 replaces its name (JSON text), $2 its seeds, $3 its label.
campaign_file() {
    echo "{\"name\": ${1:-\"tiny\"},
 \"base\": {\"particles\": {\"count\": 60}, \"silo\": {\"diameter\": 0.04},
          \"time\": {\"dt\": 1e-5, \"max_time\": 0.5, \"snapshot_interval\": 0.05}},
 \"shapes\": [{\"label\": ${3:-\"sphere\"}, \"particles\": {\"shape\": \"sphere\", \"diameter\": 0.0099}}],
 \"matrix\": {\"orifice_mm\": [30], \"rotation_hz\": [0], \"seeds\": ${2:-[1]}}}"
}

# campaign_init [NAME SEEDS LABEL]: into out/.
campaign_init() {
    campaign_file "$@" > gen/campaign.json
    "$SILO" campaign init gen/campaign.json --dir out
}

# A campaign in camp/ (setup of the database rows).
make_campaign() {
    campaign_file > gen/campaign.json
    "$SILO" campaign init gen/campaign.json --dir camp > /dev/null
}

# Overwrites page $1 (4096 bytes) of camp/campaign.db with a pattern: a damaged database.
damage_page() {
    head -c 4096 /dev/zero | tr '\0' '\132' | dd of=camp/campaign.db bs=4096 seek="$1" conv=notrunc status=none
}

# A JSON array nested $1 deep.
deep_json() {
    head -c "$1" /dev/zero | tr '\0' '['
}

# 'cg' twice on out/ (a copy of make_fill's run) with the default output: the first file stays as it was (a campaign may have
# recorded it), the second goes to cg_fields-1.h5; --force replaces the first.
cg_twice() {
    "$SILO" cg out --nr 4 --nz 6 > /dev/null || return 10
    local first
    first=$(sha256sum < out/cg_fields.h5)
    "$SILO" cg out --nr 5 --nz 6 || return 11
    [ "$(sha256sum < out/cg_fields.h5)" = "$first" ] || { echo "cg_fields.h5 was overwritten" >&2; return 12; }
    [ -f out/cg_fields-1.h5 ] || { echo "no cg_fields-1.h5" >&2; return 13; }
    "$SILO" cg out --nr 5 --nz 6 --force > /dev/null || return 14
    [ "$(sha256sum < out/cg_fields.h5)" != "$first" ] || { echo "--force did not replace it" >&2; return 15; }
    return 0
}

# A write that fails half-way: files may not grow beyond $1 KiB (SIGXFSZ ignored, so the write
# fails with EFBIG as on a full disk). No temporary file may be left behind, no result.json.
sim_file_limit() {
    small_fill > gen/c.json
    (trap '' XFSZ; ulimit -f "$1"; exec "$SILO" simulate gen/c.json --out out --quiet --threads 1)
    local rc=$?
    if find out -name '*.tmp*' | grep -q .; then echo "temporary files left: $(find out -name '*.tmp*')" >&2; return 20; fi
    [ ! -e out/result.json ] || { echo "result.json written" >&2; return 21; }
    return "$rc"
}

# ---- Crafted campaign databases and run files (what comes back from disk is input too) --------

# sql DIR STATEMENTS: runs SQL on DIR/campaign.db as another program (or a hand) could.
sql() {
    sqlite3 "$1/campaign.db" "$2"
}

# The id of the campaign's fill in DIR.
fill_id() {
    sql "$1" "SELECT id FROM tasks WHERE kind = 'fill' LIMIT 1"
}

# set_fill_id DIR NEW: the fill's id (and every reference to it) becomes NEW.
set_fill_id() {
    local old
    old=$(fill_id "$1")
    sql "$1" "PRAGMA foreign_keys = OFF;
      UPDATE tasks SET depends_on = '$2' WHERE depends_on = '$old';
      UPDATE events SET task_id = '$2' WHERE task_id = '$old';
      UPDATE tasks SET id = '$2', run_dir = NULL WHERE id = '$old';"
}

# add_artifact DIR PATH: an artifact of the fill recorded at PATH.
add_artifact() {
    sql "$1" "INSERT INTO artifacts (task_id, kind, path, size_bytes, sha256)
              VALUES ('$(fill_id "$1")', 'run_file', '$2', 18, 'ab')"
}

# A campaign in DIR ($1, default out) made by make_campaign's file.
campaign_in() {
    campaign_file > gen/campaign.json
    "$SILO" campaign init gen/campaign.json --dir "${1:-out}" > /dev/null
}

# A Slurm manifest in gen/m.json whose one task has the id $1.
bad_manifest() {
    echo "{\"backend\": \"cpu\", \"threads\": 1, \"runs_per_element\": 1,
 \"tasks\": [{\"index\": 0, \"id\": \"$1\", \"kind\": \"fill\", \"params\": {}}]}" > gen/m.json
}

# mutate FILE MUTATION: tests/hostile/mutate_hdf5_file.cpp.
mutate() {
    "${SILO_MUTATE_HDF5_FILE:?built with the tests}" "$@"
}

# escaping_pack FILE: an archive whose one entry is ../escaped (a pack that writes outside).
escaping_pack() {
    echo x > gen/f
    tar -P -C gen -cf - --transform 's,^f,../escaped,' f 2> /dev/null | zstd -q -o "$1"
    rm -f gen/f
}

# journal_pack FILE: a pack of the campaign in out/ with a random campaign.db-wal added (a pack
# that would put a journal beside the database it is merged into).
journal_pack() {
    "$SILO" campaign pack out --out gen/p.tar.zst > /dev/null
    mkdir -p gen/x
    tar --zstd -xf gen/p.tar.zst -C gen/x
    head -c 8192 /dev/urandom > gen/x/campaign.db-wal
    (cd gen/x && tar -cf - *) | zstd -q -o "$1"
    rm -rf gen/x gen/p.tar.zst
}

# id_pack FILE ID: a pack of the campaign in out/ whose database adds a finished copy of its
# discharge under the task id ID (an altered pack: a merge removes a finished task's leftovers).
id_pack() {
    "$SILO" campaign pack out --out gen/p.tar.zst > /dev/null
    mkdir -p gen/x
    tar --zstd -xf gen/p.tar.zst -C gen/x
    sqlite3 gen/x/campaign.db "INSERT INTO tasks (id, kind, params, shape, aspect_ratio, orifice_mm,
        rotation_hz, seed, depends_on, state) SELECT '$2', kind, params, shape, aspect_ratio, orifice_mm,
        rotation_hz, seed + 1, depends_on, 'done' FROM tasks WHERE kind = 'discharge' LIMIT 1"
    (cd gen/x && tar -cf - *) | zstd -q -o "$1"
    rm -rf gen/x gen/p.tar.zst
}

# zero_pack FILE MIB: a pack-like archive of one file of MIB MiB of zeros (a few kB packed).
zero_pack() {
    mkdir -p gen/zero
    head -c "$(( $2 * 1048576 ))" /dev/zero > gen/zero/campaign.db
    tar -C gen/zero -cf - campaign.db | zstd -q -19 -o "$1"
    rm -rf gen/zero
}

# experiment_table SHAPE Q: an --experiment table of one row.
experiment_table() {
    printf 'shape,D,f,Q,error\n%s,30,0,%s,1\n' "$1" "$2"
}

# runner_file_limit KIB: `campaign run out` while files may not grow beyond KIB KiB (a full disk,
# as sim_file_limit): it must pause (exit 3) with no attempt charged and every task pending, and
# once there is room again the next run goes on from there.
runner_file_limit() {
    (trap '' XFSZ; ulimit -f "$1"; exec "$SILO" campaign run out --threads 1 --progress lines)
    local rc=$?
    [ "$(sql out "SELECT SUM(attempts) FROM tasks")" = 0 ] || { echo "an attempt was charged" >&2; return 30; }
    [ "$(sql out "SELECT COUNT(*) FROM tasks WHERE state = 'pending'")" = 2 ] || { echo "not all pending" >&2; return 31; }
    "$SILO" campaign run out --threads 1 --progress none --max-tasks 1 > /dev/null 2>&1 || { echo "no resume" >&2; return 32; }
    [ "$(sql out "SELECT state || attempts FROM tasks WHERE kind = 'fill'")" = done1 ] || { echo "fill not done" >&2; return 33; }
    return "$rc"
}

# worker_after DAMAGE: the paused discharge's checkpoints damaged by DAMAGE (run in its
# checkpoints/), submitted to a Slurm that is a script printing a job id (gen/bin/sbatch), then its
# element run by `silo campaign worker` as a compute node would: the worker must say what it does
# with the run (resume_state.hpp) and archive what cannot be resumed, as the local runner does.
worker_after() {
    paused_discharge || return
    (cd "out/tasks/$D/run/checkpoints" && eval "$1") || return 80
    mkdir -p gen/bin && printf '#!/bin/sh\necho 4242\n' > gen/bin/sbatch && chmod +x gen/bin/sbatch
    PATH="$W/gen/bin:$PATH" "$SILO" campaign submit out --scheduler slurm > /dev/null 2>&1 || return 81
    "$SILO" campaign worker out --index 0 --manifest out/slurm/manifest-1.json || return 82
    [ -d "out/tasks/$D/unresumable-1" ] || { echo "nothing archived" >&2; return 83; }
    grep -q "checkpoint missing" "out/tasks/$D/simulate.log" || { echo "simulate.log does not say it" >&2; return 84; }
}

# worker_notes_synced: worker_after's run of the paused discharge without its checkpoint state
# (the worker archives it and starts it afresh), then `campaign sync` twice: the worker's note is
# an event of the task (resume_failed, the worker's id), once, and its notes file is gone.
worker_notes_synced() {
    worker_after 'rm ./*.ckpt' > /dev/null 2>&1 || return
    "$SILO" campaign sync out || return 85
    "$SILO" campaign sync out > /dev/null || return 86
    [ ! -e "out/tasks/$D/slurm_notes.json" ] || { echo "notes file left" >&2; return 87; }
    echo "resume_failed events: $(sql out "SELECT COUNT(*) FROM events WHERE kind = 'resume_failed' AND task_id = '$D'
                                            AND worker LIKE 'slurm:%' AND message LIKE 'checkpoint missing%'")"
}

# claim_on_full_disk KIB: `campaign run out` while files may not grow beyond KIB KiB and another
# reader holds the database open (so its -shm exists and only the write-ahead log must grow, as
# on a disk that fills between two claims): the claim itself cannot be written. The runner must
# pause (exit 3) with every task pending and no attempt charged, not retry the claim forever;
# with room again the next run goes on.
claim_on_full_disk() {
    local rc
    hold_database_open out
    (trap '' XFSZ; ulimit -f "$1"; exec timeout 60 "$SILO" campaign run out --threads 1 --progress lines)
    rc=$?
    release_database
    [ "$(sql out "SELECT SUM(attempts) FROM tasks")" = 0 ] || { echo "an attempt was charged" >&2; return 70; }
    [ "$(sql out "SELECT COUNT(*) FROM tasks WHERE state = 'pending'")" = 2 ] || { echo "not all pending" >&2; return 71; }
    "$SILO" campaign run out --threads 1 --progress none --max-tasks 1 > /dev/null 2>&1 || { echo "no resume" >&2; return 72; }
    [ "$(sql out "SELECT state || attempts FROM tasks WHERE kind = 'fill'")" = done1 ] || { echo "fill not done" >&2; return 73; }
    return "$rc"
}

# hold_database_open DIR: an sqlite3 reader keeps DIR/campaign.db open (until release_database), so
# that its -shm exists and a runner under a file-size limit need not create one: only the
# write-ahead log must grow, as on a disk that fills while a campaign runs.
hold_database_open() {
    mkfifo gen/hold.fifo
    sqlite3 "$1/campaign.db" < gen/hold.fifo > /dev/null &
    HOLDER=$!
    exec 9> gen/hold.fifo
    echo "SELECT COUNT(*) FROM tasks;" >&9
    sleep 0.3
}
release_database() {
    exec 9>&-
    wait "$HOLDER"
}

# The discharge of the campaign in out/ (made by in_run_campaign_in with no field bins, whose
# analysis writes no file) run to the end, put back to pending with its finished run, then run again while
# files may not grow beyond $1 KiB and a reader holds the database open: the claim fits in the
# write-ahead log, the result (complete) does not, and SQLite says only "disk I/O error". The
# runner must pause (exit 3) with no attempt charged, the finished run kept as it is; the next
# start records it from its result.json without running it again.
record_on_full_disk() {
    local d run_h5 attempts rc
    finished_discharge_back_to_pending || return
    d=$D
    run_h5=$(sha256sum < "out/tasks/$d/run/run.h5")
    attempts=$(grep -c ' attempt ' "out/tasks/$d/simulate.log")
    hold_database_open out
    (trap '' XFSZ; ulimit -f "$1"; exec timeout 60 "$SILO" campaign run out --threads 1 --progress lines)
    rc=$?
    release_database
    [ "$(sql out "SELECT COUNT(*) FROM results WHERE task_id = '$d'")" = 0 ] || { echo "recorded after all" >&2; return 90; }
    [ -f "out/tasks/$d/run/result.json" ] && [ ! -e "out/tasks/$d/failed-1" ] || { echo "finished run moved" >&2; return 91; }
    "$SILO" campaign run out --threads 1 --progress none > /dev/null 2>&1 || { echo "not recorded at the next start" >&2; return 92; }
    [ "$(sql out "SELECT state || attempts FROM tasks WHERE id = '$d'")" = done1 ] || { echo "attempt charged" >&2; return 93; }
    [ "$(sha256sum < "out/tasks/$d/run/run.h5")" = "$run_h5" ] || { echo "run.h5 changed" >&2; return 94; }
    [ "$(grep -c ' attempt ' "out/tasks/$d/simulate.log")" = "$attempts" ] || { echo "the discharge ran again" >&2; return 95; }
    return "$rc"
}

# slurm_done_result DIR: a Slurm element's result of the fill of DIR, done, naming no artifact.
slurm_done_result() {
    local d
    d="$1/tasks/$(fill_id "$1")"
    mkdir -p "$d"
    echo '{"status": "done", "worker": "slurm:1_0:h", "job": "1_0",
 "output": {"result": {}, "orifice_averages": [], "aeff_profile": [], "artifacts": []}}' > "$d/slurm_result.json"
}

# sync_on_full_disk KIB: `campaign sync out` while files may not grow beyond KIB KiB and a reader
# holds the database open: the fill's Slurm result cannot be recorded. sync must end with exit 3,
# the task pending with no attempt (not claimed without its result) and the result waiting; with
# room the next sync records it.
sync_on_full_disk() {
    local f rc
    f=$(fill_id out)
    hold_database_open out
    (trap '' XFSZ; ulimit -f "$1"; exec "$SILO" campaign sync out)
    rc=$?
    release_database
    [ "$(sql out "SELECT state || attempts FROM tasks WHERE id = '$f'")" = pending0 ] || { echo "claimed without its result" >&2; return 100; }
    [ -f "out/tasks/$f/slurm_result.json" ] || { echo "the result was moved" >&2; return 101; }
    "$SILO" campaign sync out > /dev/null || { echo "no sync with room" >&2; return 102; }
    [ "$(sql out "SELECT state || attempts FROM tasks WHERE id = '$f'")" = done1 ] || { echo "not recorded" >&2; return 103; }
    return "$rc"
}

# skip REASON: the row cannot be tried here; ctest reports it skipped (SKIP_RETURN_CODE 77).
skip() {
    echo "SKIPPED: $*" >&2
    exit 77
}

# read_only DIR: DIR cannot be written by the command that follows (run through as_reader):
# as root, which may write anywhere, that command runs as nobody. Skipped where nobody cannot
# be become or cannot reach the work directory (closed parents): a chmod alone proves nothing
# to root.
read_only() {
    chmod -R a+rX "$W" && chmod -R a-w "$1" || return
    if [ "$(id -u)" = 0 ]; then
        as_reader true 2> /dev/null || skip "cannot run as nobody (setpriv) here"
        as_reader test -r "$1" || skip "nobody cannot reach $W (a parent directory is closed)"
    fi
}
as_reader() {
    if [ "$(id -u)" = 0 ]; then setpriv --reuid=65534 --regid=65534 --clear-groups -- "$@"; else "$@"; fi
}

# on_read_only_mount DIR COMMAND...: COMMAND with DIR bind-mounted read-only over itself in a
# mount namespace of its own, so that even root gets EROFS. Check with can_mount_read_only.
on_read_only_mount() {
    local dir=$1
    shift
    unshare -m -- sh -c 'mount --bind "$1" "$1" && mount -o remount,bind,ro "$1" && shift && exec "$@"' sh "$dir" "$@"
}
can_mount_read_only() {
    mkdir -p gen/ro && on_read_only_mount gen/ro sh -c '! touch gen/ro/x 2> /dev/null' 2> /dev/null ||
        skip "no read-only bind mount here (needs a mount namespace: unshare -m and mount as root)"
}

# wal_left_behind DIR SQL: SQL committed to DIR/campaign.db by a process killed before it
# closed the database, as a runner killed with -9 leaves it: the commit is only in
# campaign.db-wal (beside its -shm).
wal_left_behind() {
    local pid k
    mkfifo gen/sql.fifo
    sqlite3 "$1/campaign.db" < gen/sql.fifo > gen/sql.out &
    pid=$!
    exec 9> gen/sql.fifo
    echo "$2; SELECT 'committed';" >&9
    for k in $(seq 100); do grep -q committed gen/sql.out 2> /dev/null && break; sleep 0.05; done
    kill -9 "$pid"
    wait "$pid" 2> /dev/null
    exec 9>&-
    [ -s "$1/campaign.db-wal" ] || { echo "no -wal left" >&2; return 1; }
}

# The campaign in out/ run to the end, then its discharge put back to pending with its finished
# run directory (as after a runner that died before recording it); sets D to its id.
# Returns 40 if the campaign does not finish, 41 if the database cannot be changed.
finished_discharge_back_to_pending() {
    "$SILO" campaign run out --threads 1 --progress none > /dev/null 2>&1 || return 40
    D=$(sql out "SELECT id FROM tasks WHERE kind = 'discharge'")
    sql out "DELETE FROM results WHERE task_id = '$D'; DELETE FROM artifacts WHERE task_id = '$D';
             DELETE FROM orifice_averages WHERE task_id = '$D'; DELETE FROM aeff_profiles WHERE task_id = '$D';
             UPDATE tasks SET state = 'pending', worker = NULL, attempts = 0 WHERE id = '$D'" || return 41
}

# The campaign in out/ run to the end, then its discharge put back to pending with its finished
# run directory (as after a runner that died before recording it) and its file $1 (run.h5,
# analysis.h5) rewritten by mutate (the rest of the arguments): the next run's analysis must fail
# that attempt with the reason, not crash, and the campaign go on (the next attempt runs the
# discharge again).
analysis_of_bad_file() {
    local D d file=$1
    shift
    finished_discharge_back_to_pending || return
    d=$D
    mutate "out/tasks/$d/run/$file" "$@" || return 42
    "$SILO" campaign run out --threads 1 --progress lines
}
analysis_of_bad_run() {
    analysis_of_bad_file run.h5 "$@"
}

# A campaign in out/ whose discharge runs the in-run analysis (analysis.h5 and its field maps,
# cg_fields.h5, written by the run itself); $1: more members of the campaign file, each followed by
# a comma.
in_run_campaign_in() {
    campaign_file | sed 's/"matrix"/"analysis": {"in_run": {"interval": 0.05}, "fields": {"times": [0.2, 0.4], "half_width": 0.1}},\n '"${1:-}"' "matrix"/' > gen/campaign.json
    "$SILO" campaign init gen/campaign.json --dir out > /dev/null
}

# The campaign in out/ run to the end, the discharge's file $1 rewritten by mutate (the rest of
# the arguments), then `silo report` into out/rep: a run whose file cannot be read is left out of
# its figures with the reason, and the report is written.
report_of_bad_file() {
    local D file=$1
    shift
    "$SILO" campaign run out --threads 1 --progress none > /dev/null 2>&1 || return 60
    D=$(sql out "SELECT id FROM tasks WHERE kind = 'discharge'")
    mutate "out/tasks/$D/run/$file" "$@" || return 61
    "$SILO" report out --out out/rep
}

# slurm_result_with_artifact DIR PATH: a Slurm element's result for the fill of DIR that names
# the artifact PATH.
slurm_result_with_artifact() {
    local d
    d="$1/tasks/$(fill_id "$1")"
    shift
    mkdir -p "$d"
    echo "{\"status\": \"done\", \"worker\": \"slurm:1_0:h\", \"job\": \"1_0\",
 \"output\": {\"result\": {}, \"orifice_averages\": [], \"aeff_profile\": [],
  \"artifacts\": [{\"kind\": \"run_file\", \"path\": \"$1\", \"size_bytes\": 1, \"sha256\": \"ab\"}]}}" > "$d/slurm_result.json"
}

# The campaign in out/ run to the end, its discharge put back to pending with its finished run
# (as after a runner that died before recording it), then run again while files may not grow
# beyond $1 KiB: the analysis cannot write cg_fields.h5. The runner must pause (exit 3) with the
# finished run kept as it is and no attempt charged; with room again it is only analysed.
analysis_on_full_disk() {
    local D d
    finished_discharge_back_to_pending || return
    d=$D
    rm -f "out/tasks/$d/run/cg_fields.h5" "out/tasks/$d/run/cg_fields.xdmf"
    local run_h5
    run_h5=$(sha256sum < "out/tasks/$d/run/run.h5")
    (trap '' XFSZ; ulimit -f "$1"; exec "$SILO" campaign run out --threads 1 --progress lines)
    local rc=$?
    [ "$(sql out "SELECT state || attempts FROM tasks WHERE id = '$d'")" = pending0 ] || { echo "attempt charged" >&2; return 43; }
    [ -f "out/tasks/$d/run/result.json" ] && [ ! -e "out/tasks/$d/failed-1" ] || { echo "finished run moved" >&2; return 44; }
    [ "$(sha256sum < "out/tasks/$d/run/run.h5")" = "$run_h5" ] || { echo "run.h5 changed" >&2; return 45; }
    "$SILO" campaign run out --threads 1 --progress none > /dev/null 2>&1 || { echo "no analysis" >&2; return 46; }
    [ "$(sql out "SELECT state || attempts FROM tasks WHERE id = '$d'")" = done1 ] || { echo "not done" >&2; return 47; }
    return "$rc"
}

# The campaign in out/ with its fill done and its 3 s discharge (checkpoints every 0.2 s of wall
# time) paused by the wall budget after 1 s, as `run --for` leaves it; sets D to its id.
paused_discharge() {
    campaign_file | sed 's/"max_time": 0.5, /"max_time": 3, "checkpoint_wall_interval": 0.2, /' > gen/campaign.json
    "$SILO" campaign init gen/campaign.json --dir out > /dev/null || return 50
    "$SILO" campaign run out --threads 1 --progress none --max-tasks 1 > /dev/null 2>&1 || return 51
    "$SILO" campaign run out --threads 1 --progress none --for 1s > /dev/null 2>&1 || return 52
    D=$(sql out "SELECT id FROM tasks WHERE kind = 'discharge' AND error LIKE 'paused:%'")
    [ -n "$D" ] || { echo "the discharge was not paused" >&2; return 53; }
    [ "$(ls out/tasks/"$D"/run/checkpoints/*.ckpt | wc -l)" = 2 ] || { echo "not two checkpoints" >&2; return 54; }
}

# resume_after DAMAGE EVENT HOW: the paused discharge's checkpoints damaged by DAMAGE (a command
# run in its checkpoints/), then status, and a run of one more second: both must say what
# happens, the runner must record EVENT, and the child must start as HOW says ("resuming" or
# "afresh").
resume_after() {
    local started
    paused_discharge || return
    (cd "out/tasks/$D/run/checkpoints" && eval "$1") || return 55
    "$SILO" campaign status out || return 56
    "$SILO" campaign run out --threads 1 --progress lines --for 1s 2>&1 || return 57
    [ "$2" = - ] || [ "$(sql out "SELECT COUNT(*) FROM events WHERE kind = '$2' AND task_id = '$D'")" = 1 ] ||
        { echo "no $2 event" >&2; return 58; }
    started=$(sql out "SELECT message FROM events WHERE kind = 'started' AND task_id = '$D' ORDER BY id DESC LIMIT 1")
    case "$3:$started" in
    resuming:*resuming*) ;;
    afresh:*resuming*) echo "resumed: $started" >&2; return 59 ;;
    afresh:*) ;;
    *) echo "did not resume: $started" >&2; return 59 ;;
    esac
}

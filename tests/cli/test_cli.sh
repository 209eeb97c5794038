#!/usr/bin/env bash
# Command-line tests of `silo`, one case per ctest test:
#   test_cli.sh PATH_TO_SILO CASE
# Bad input (unknown key, wrong type, impossible geometry, malformed JSON, missing or mismatched
# initial state) must give exactly one line on stderr naming the field and the value, exit code
# 2, and leave no run directory nor any other file behind. `--version` and `--help` work, a small
# fill runs, a halted run resumes, and a finished run directory is never overwritten.
set -u

SILO=${1:?usage: test_cli.sh PATH_TO_SILO CASE}
CASE=${2:?usage: test_cli.sh PATH_TO_SILO CASE}

WORK=$(mktemp -d "${TMPDIR:-/tmp}/silo_test_cli.XXXXXX")
IO=$(mktemp -d "${TMPDIR:-/tmp}/silo_test_cli_io.XXXXXX")
trap 'rm -rf "$WORK" "$IO"' EXIT
cd "$WORK" || exit 1

fail() {
    echo "FAIL [$CASE]: $*" >&2
    for f in "$IO"/stdout "$IO"/stderr; do
        [ -s "$f" ] && { echo "--- $(basename "$f"):" >&2; cat "$f" >&2; }
    done
    exit 1
}

listing() { (cd "$WORK" && find . | LC_ALL=C sort); }

# A small fill of spheres (about a second): the start of the discharge cases.
FILL_JSON='{"name": "cli-fill", "protocol": "fill", "seed": 2,
  "particles": {"shape": "sphere", "diameter": 0.0099, "count": 60},
  "silo": {"diameter": 0.05},
  "time": {"dt": 1e-5, "max_time": 2.0, "snapshot_interval": 0}}'

make_fill() {
    echo "$FILL_JSON" > fill.json
    "$SILO" simulate fill.json --out fill --threads 1 --quiet > "$IO/stdout" 2> "$IO/stderr" ||
        fail "the reference fill failed (exit $?)"
    [ -f fill/final_state.ckpt ] || fail "the reference fill left no final_state.ckpt"
}

# A discharge config of the fill's particles: $1 = silo object, $2 = discharge object,
# $3 = particle count (default: the fill's).
discharge_json() {
    cat <<EOF
{"name": "cli-discharge", "protocol": "discharge", "seed": 2,
 "particles": {"shape": "sphere", "diameter": 0.0099, "count": ${3:-60}},
 "silo": $1,
 "time": {"dt": 1e-5, "max_time": 0.05, "snapshot_interval": 0},
 "discharge": $2}
EOF
}

# expect_bad_input CONFIG_FILE EXPECTED_SUBSTRING...
expect_bad_input() {
    local cfg=$1
    shift
    local before
    before=$(listing)
    "$SILO" simulate "$cfg" --out "$WORK/out" --quiet > "$IO/stdout" 2> "$IO/stderr"
    local rc=$?
    [ "$rc" -eq 2 ] || fail "exit code $rc, want 2"
    local lines
    lines=$(awk 'END { print NR }' "$IO/stderr")
    [ "$lines" -eq 1 ] || fail "$lines lines on stderr, want exactly 1"
    for want in "$@"; do
        grep -qF -- "$want" "$IO/stderr" || fail "stderr does not mention '$want'"
    done
    [ ! -e "$WORK/out" ] || fail "a run directory was created"
    [ "$(listing)" = "$before" ] || fail "files were left behind: $(diff <(echo "$before") <(listing))"
    echo "ok [$CASE]: $(cat "$IO/stderr")"
}

case "$CASE" in
version)
    out=$("$SILO" --version) || fail "--version exited $?"
    echo "$out" | grep -Eq '^silo [0-9]+\.[0-9]+\.[0-9]+' || fail "--version printed '$out'"
    echo "ok [$CASE]: $out"
    ;;
help)
    out=$("$SILO" --help) || fail "--help exited $?"
    echo "$out" | grep -Eq '^ *simulate ' || fail "--help does not list simulate: $out"
    out=$("$SILO" simulate --help) || fail "simulate --help exited $?"
    for opt in --out --threads --resume --quiet; do
        echo "$out" | grep -qF -- "$opt" || fail "simulate --help does not list $opt"
    done
    echo "ok [$CASE]"
    ;;
unknown_key)
    echo '{"particles": {"shape": "sphere", "colour": "red"}}' > bad.json
    expect_bad_input bad.json "particles.colour" "unknown key"
    ;;
unknown_top_key)
    echo '{"protocol": "fill", "orifice": 0.05}' > bad.json
    expect_bad_input bad.json "'orifice'" "unknown key"
    ;;
wrong_type)
    echo '{"particles": {"shape": "sphere", "count": "many"}}' > bad.json
    expect_bad_input bad.json "particles.count" '"many"' "integer"
    ;;
wrong_type_number)
    echo '{"silo": {"diameter": [0.1]}}' > bad.json
    expect_bad_input bad.json "silo.diameter" "[0.1]" "number"
    ;;
negative_orifice)
    make_fill
    discharge_json '{"diameter": 0.05, "orifice_diameter": -0.01}' \
        '{"initial_state": "fill/final_state.ckpt"}' > bad.json
    expect_bad_input bad.json "silo.orifice_diameter" "-0.01"
    ;;
zero_orifice)
    make_fill
    discharge_json '{"diameter": 0.05, "orifice_diameter": 0}' \
        '{"initial_state": "fill/final_state.ckpt"}' > bad.json
    expect_bad_input bad.json "silo.orifice_diameter" "= 0"
    ;;
orifice_wider_than_silo)
    make_fill
    discharge_json '{"diameter": 0.05, "orifice_diameter": 0.07}' \
        '{"initial_state": "fill/final_state.ckpt"}' > bad.json
    expect_bad_input bad.json "silo.orifice_diameter" "0.07" "silo.diameter"
    ;;
silo_diameter_not_positive)
    echo '{"particles": {"shape": "sphere"}, "silo": {"diameter": -0.05}}' > bad.json
    expect_bad_input bad.json "silo.diameter" "-0.05"
    ;;
malformed_json)
    printf '{"name": "x",\n "seed": 1,\n' > bad.json
    expect_bad_input bad.json "bad.json" "not valid JSON" "line"
    ;;
missing_initial_state)
    discharge_json '{"diameter": 0.05, "orifice_diameter": 0.03}' '{"clog_time": 1.0}' > bad.json
    expect_bad_input bad.json "discharge.initial_state" "required"
    ;;
initial_state_not_found)
    discharge_json '{"diameter": 0.05, "orifice_diameter": 0.03}' \
        '{"initial_state": "no/such/final_state.ckpt"}' > bad.json
    expect_bad_input bad.json "discharge.initial_state" "no/such/final_state.ckpt"
    ;;
initial_state_mismatch)
    # The fill holds 60 particles; this discharge says 80.
    make_fill
    discharge_json '{"diameter": 0.05, "orifice_diameter": 0.03}' \
        '{"initial_state": "fill/final_state.ckpt"}' 80 > bad.json
    expect_bad_input bad.json "particles.count" "80"
    ;;
simulate_fill)
    make_fill
    [ -f fill/result.json ] || fail "no result.json"
    grep -q '"status": "completed"' fill/result.json || fail "fill did not complete: $(cat fill/result.json)"
    for f in config.json run.h5 run.xdmf final_state.ckpt; do
        [ -f "fill/$f" ] || fail "fill/$f missing"
    done
    [ ! -s "$IO/stderr" ] || fail "--quiet run wrote to stderr"
    echo "ok [$CASE]: $(head -c 300 "$IO/stdout")"
    ;;
halt_resume_refuse)
    echo "$FILL_JSON" > fill.json
    "$SILO" simulate fill.json --out run --threads 1 --quiet --checkpoint-every-steps 1000 --halt-after-steps 3000 \
        > "$IO/stdout" 2> "$IO/stderr" || fail "halted run exited $?"
    [ ! -e run/result.json ] || fail "a halted run must not write result.json"
    ls run/checkpoints/*.ckpt > /dev/null 2>&1 || fail "a halted run must leave checkpoints"
    # Without --resume the unfinished run is refused.
    "$SILO" simulate fill.json --out run --threads 1 --quiet > "$IO/stdout" 2> "$IO/stderr"
    rc=$?
    [ "$rc" -eq 2 ] || fail "unfinished directory without --resume: exit $rc, want 2"
    grep -qF -- "--resume" "$IO/stderr" || fail "the refusal should point at --resume"
    "$SILO" simulate fill.json --out run --threads 1 --quiet --resume > "$IO/stdout" 2> "$IO/stderr" ||
        fail "resume exited $?"
    grep -q '"status": "completed"' run/result.json || fail "resumed fill did not complete"
    # A straight run gives the same result (wall time aside).
    "$SILO" simulate fill.json --out straight --threads 1 --quiet > "$IO/stdout" 2> "$IO/stderr" || fail "straight run exited $?"
    strip() { grep -Ev '"(wall_seconds|particle_steps_per_second)"' "$1"; }
    [ "$(strip run/result.json)" = "$(strip straight/result.json)" ] ||
        fail "resumed and straight result.json differ: $(diff <(strip run/result.json) <(strip straight/result.json))"
    # A finished directory is refused, and left as it was.
    sum_before=$(cd run && find . -type f -exec md5sum {} + | LC_ALL=C sort)
    "$SILO" simulate fill.json --out run --threads 1 --quiet --resume > "$IO/stdout" 2> "$IO/stderr"
    rc=$?
    [ "$rc" -eq 2 ] || fail "finished directory: exit $rc, want 2"
    [ "$(awk 'END { print NR }' "$IO/stderr")" -eq 1 ] || fail "want one line on stderr"
    grep -qF "refusing to overwrite" "$IO/stderr" || fail "the refusal should say so"
    sum_after=$(cd run && find . -type f -exec md5sum {} + | LC_ALL=C sort)
    [ "$sum_before" = "$sum_after" ] || fail "the finished run's files changed"
    echo "ok [$CASE]: $(cat "$IO/stderr")"
    ;;
*)
    fail "unknown case '$CASE'"
    ;;
esac
exit 0

#!/usr/bin/env bash
# Bad input to `silo selftest`: one line on stderr naming the option, the value and what is
# allowed, exit code 2, nothing run.
#   test_selftest_cli.sh PATH_TO_SILO CASE
set -u
SILO=${1:?usage: test_selftest_cli.sh PATH_TO_SILO CASE}
CASE=${2:?usage: test_selftest_cli.sh PATH_TO_SILO CASE}
ERR=$(mktemp "${TMPDIR:-/tmp}/silo_selftest_cli.XXXXXX")
trap 'rm -f "$ERR"' EXIT

expect_bad() {  # expect_bad WORD... -- ARGS...
    local words=()
    while [ "$1" != "--" ]; do words+=("$1"); shift; done
    shift
    "$SILO" selftest "$@" > /dev/null 2> "$ERR"
    local rc=$?
    [ "$rc" -eq 2 ] || { echo "FAIL [$CASE]: exit $rc, want 2"; cat "$ERR"; exit 1; }
    for w in "${words[@]}"; do
        grep -qF -- "$w" "$ERR" || { echo "FAIL [$CASE]: stderr does not name '$w':"; cat "$ERR"; exit 1; }
    done
    [ "$(grep -c . "$ERR")" -le 2 ] || { echo "FAIL [$CASE]: more than a line or two on stderr:"; cat "$ERR"; exit 1; }
}

case "$CASE" in
    bad_backend) expect_bad --backend gpu cpu cuda -- --backend gpu ;;
    bad_device) expect_bad --device -1 -- --backend cuda --device -1 ;;
    extra_argument) expect_bad surplus -- surplus ;;
    *) echo "unknown case $CASE"; exit 1 ;;
esac
echo "ok [$CASE]"

#!/usr/bin/env bash
# Hostile and broken input, one table row of cases.txt per ctest test:
#   test_hostile.sh PATH_TO_SILO CASES_FILE CASE
# Each case runs in a fresh directory W holding bystander files (victim/, in/, ...). The command
# must end with the row's exit code; for exit code 2 stderr is exactly one line (unless the row
# says otherwise) naming what the row lists, and nothing at all changed: every file under W is
# checksummed before and after. For other exit codes only W/out (the target) may change.
# Nothing printed may hold a control character (ANSI escapes from names must not reach a terminal).
set -u

SILO=${1:?usage: test_hostile.sh SILO CASES_FILE CASE}
CASES=${2:?usage: test_hostile.sh SILO CASES_FILE CASE}
CASE=${3:?usage: test_hostile.sh SILO CASES_FILE CASE}
SILO=$(realpath "$SILO")
HERE=$(cd "$(dirname "$0")" && pwd)

W=$(mktemp -d "${TMPDIR:-/tmp}/silo_hostile.XXXXXX")
IO=$(mktemp -d "${TMPDIR:-/tmp}/silo_hostile_io.XXXXXX")
trap 'chmod -R u+w "$W" 2>/dev/null; rm -rf "$W" "$IO"' EXIT
cd "$W" || exit 1

fail() {
    echo "FAIL [$CASE]: $*" >&2
    for f in "$IO"/stdout "$IO"/stderr; do
        [ -s "$f" ] && { echo "--- $(basename "$f"):" >&2; head -c 4000 "$f" | cat -v >&2; echo >&2; }
    done
    exit 1
}

# shellcheck source=fixtures.sh
source "$HERE/fixtures.sh"

row=$(grep -E "^$CASE[[:space:]]*\|" "$CASES" | head -n 1)
[ -n "$row" ] || fail "no row '$CASE' in $CASES"
IFS='|' read -r _ want_rc expects setup command <<< "$row"
trim() { local s=$1; s=${s#"${s%%[![:space:]]*}"}; echo "${s%"${s##*[![:space:]]}"}"; }
want_rc=$(trim "$want_rc"); expects=$(trim "$expects"); setup=$(trim "$setup"); command=$(trim "$command")

bystanders
if [ "$setup" != "-" ]; then
    eval "$setup" > "$IO/setup.log" 2>&1 || { cat "$IO/setup.log" >&2; fail "setup '$setup' failed"; }
fi

# Every file and directory under W with its checksum, but gen/ (inputs the helpers made);
# $1 = a further path to leave out ("" for none).
state() {
    (cd "$W" && find . -path ./gen -prune -o ${1:+-path "./$1" -prune -o} -print | LC_ALL=C sort | while read -r p; do
        if [ -f "$p" ]; then echo "$p $(sha256sum < "$p" | cut -c1-16)"; else echo "$p"; fi
    done)
}
before_all=$(state "")
before_rest=$(state out)

eval "$command" > "$IO/stdout" 2> "$IO/stderr"
rc=$?

# "2out": exit code 2 after the target was written to (an I/O error half-way); only files
# outside out/ are compared.
partial=no
case "$want_rc" in
2out) want_rc=2; partial=yes ;;
esac
[ "$rc" -eq "$want_rc" ] || fail "exit code $rc, want $want_rc"
if LC_ALL=C grep -q $'[\x01-\x08\x0b-\x1f\x7f]' "$IO/stdout" "$IO/stderr"; then
    fail "output holds control characters"
fi
if [ "$rc" -eq 2 ]; then
    lines=$(awk 'END { print NR }' "$IO/stderr")
    [ "$lines" -eq 1 ] || fail "$lines lines on stderr, want exactly 1"
fi
if [ "$rc" -eq 2 ] && [ "$partial" = no ]; then
    [ "$(state "")" = "$before_all" ] || fail "files changed: $(diff <(echo "$before_all") <(state ""))"
else
    [ "$(state out)" = "$before_rest" ] || fail "files outside out/ changed: $(diff <(echo "$before_rest") <(state out))"
fi
if [ "$expects" != "-" ]; then
    IFS=';' read -r -a wants <<< "$expects"
    for want in "${wants[@]}"; do
        want=$(trim "$want")
        if [ "${want#!}" != "$want" ]; then
            ! grep -qF -- "${want#!}" "$IO/stdout" "$IO/stderr" || fail "output mentions '${want#!}'"
        else
            cat "$IO/stdout" "$IO/stderr" | grep -qF -- "$want" || fail "output does not mention '$want'"
        fi
    done
fi
echo "ok [$CASE]: $(head -n 3 "$IO/stderr")"
exit 0

#!/usr/bin/env bash
# scripts/check_format.sh accepts a file in the style of .clang-format and refuses one that is
# not, naming it.
set -euo pipefail
check=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

printf 'int twice(int x) { return 2 * x; }\n' > "$tmp/formatted.cpp"
printf 'int  twice( int x ){\nreturn 2*x;}\n' > "$tmp/unformatted.cpp"

set +e
"$check" "$tmp/formatted.cpp" > "$tmp/accepted.log" 2>&1
accepted=$?
"$check" "$tmp/unformatted.cpp" > "$tmp/refused.log" 2>&1
refused=$?
set -e
[ "$accepted" -eq 77 ] && { cat "$tmp/accepted.log"; exit 77; }
[ "$accepted" -eq 0 ] || { echo "a formatted file was refused (exit $accepted):"; cat "$tmp/accepted.log"; exit 1; }
[ "$refused" -eq 1 ] || { echo "an unformatted file was accepted (exit $refused)"; cat "$tmp/refused.log"; exit 1; }
grep -q "unformatted.cpp:1:" "$tmp/refused.log" || { echo "the refusal does not name the file:"; cat "$tmp/refused.log"; exit 1; }
echo "formatted accepted, unformatted refused"

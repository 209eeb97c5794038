#!/usr/bin/env bash
# Whether C and C++ sources are as clang-format leaves them with .clang-format (CI runs it as
# the ctest `format_check`). The files that were not formatted when the check came in are listed
# in scripts/format_exempt.txt: the tree has not been reformatted as a whole, so the check holds
# every other file to the style, new ones included, and never fails on a file nobody touched.
#   scripts/check_format.sh                  every tracked source not exempt
#   scripts/check_format.sh FILE...          these files, exempt or not
#   scripts/check_format.sh --changed BASE   the lines changed since BASE, in every file
# Exit 0: formatted; 1: not (clang-format names the places); 2: bad usage; 77: not checked here
# (no git checkout, or no clang-format of the major version the list was made with: others
# format some constructs differently).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
exempt="$root/scripts/format_exempt.txt"
want_major=$(sed -n 's/^# clang-format major version: *\([0-9]*\)$/\1/p' "$exempt")

if ! command -v clang-format > /dev/null; then
  echo "check_format: no clang-format (Debian: clang-format); not checked"
  exit 77
fi
major=$(clang-format --version | sed -n 's/.*version \([0-9]*\)\..*/\1/p')
if [ "$major" != "$want_major" ]; then
  echo "check_format: clang-format $major here, the list is for $want_major; not checked"
  exit 77
fi
style="--style=file:$root/.clang-format"

if [ "${1:-}" = "--changed" ]; then
  [ $# -eq 2 ] || { echo "usage: scripts/check_format.sh --changed BASE" >&2; exit 2; }
  out=$(git -C "$root" clang-format --binary "$(command -v clang-format)" --style=file --diff "$2" -- \
        '*.cpp' '*.hpp' '*.h' '*.cu' '*.cuh')
  case "$out" in
    "" | *"did not modify"* | *"no modified files"*) exit 0 ;;
    *) printf '%s\n' "$out"; echo "check_format: lines changed since $2 are not formatted (git clang-format $2)"; exit 1 ;;
  esac
fi

if [ $# -gt 0 ]; then
  files=("$@")
else
  git -C "$root" rev-parse --git-dir > /dev/null 2>&1 || { echo "check_format: not a git checkout; not checked"; exit 77; }
  mapfile -t files < <(cd "$root" && git ls-files '*.cpp' '*.hpp' '*.h' '*.cu' '*.cuh' |
                       grep -v -x -F -f <(grep -v '^#' "$exempt" | grep -v '^$') || true)
  files=("${files[@]/#/$root/}")
fi
if ! clang-format "$style" --dry-run --Werror "${files[@]}"; then
  echo "check_format: not formatted (clang-format -i FILE, or git clang-format for changed lines only)"
  exit 1
fi
echo "check_format: ${#files[@]} files formatted"

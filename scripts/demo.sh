#!/usr/bin/env bash
# The main job on a fresh machine: the demo campaign (configs/demo.json) on the CPU, then its
# report. Output in demo/ (campaign directory demo/campaign, report demo/report).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
silo="$build/app/silo"
out=demo
mkdir -p "$out"
if "$silo" campaign --help >/dev/null 2>&1; then
  [ -f "$out/campaign/campaign.db" ] || "$silo" campaign init configs/demo.json --dir "$out/campaign"
  "$silo" campaign run "$out/campaign" --workers 2 --threads 1
  "$silo" campaign status "$out/campaign"
  if "$silo" report --help >/dev/null 2>&1; then
    "$silo" report "$out/campaign" --out "$out/report"
    echo "report: $out/report/index.html"
  fi
else
  # Engine only: a small fill and its discharge.
  [ -f "$out/fill/result.json" ] || "$silo" simulate configs/small-fill-spheres.json --out "$out/fill" --resume
  [ -f "$out/discharge/result.json" ] || "$silo" simulate configs/small-discharge-spheres.json --out "$out/discharge" --resume
fi

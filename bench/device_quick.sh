#!/usr/bin/env bash
# A short device call: bench/device_check.sh's stages fill (only without a settled packing), bench
# (the tree), onepass (the one-pass step), barrier (the tree with the two-level grid barrier), base
# (every baseline in .device/base/, packed by scripts/prepare_device.sh) and batches (16, 64 and
# the batch of 32 with the conditional graph), plus the stages named as arguments (tests, memcheck,
# ncu), within SILO_DEVICE_BUDGET_S (default 540 s). Results: $OUT/device_check.tgz (file them
# with scripts/save_device_results.sh).
# Run from the repository root on the GPU machine: bash bench/device_quick.sh [tests] [ncu]
SILO_DEVICE_STAGES="fill bench onepass barrier base batches $*" exec bash "$(dirname "$0")/device_check.sh"

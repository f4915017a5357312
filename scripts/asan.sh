#!/usr/bin/env bash
# Debug build with AddressSanitizer + UndefinedBehaviorSanitizer, and the suite run under it.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake --preset debug-asan > /dev/null
cmake --build build-asan -j "$(nproc)"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# Open MPI's own allocations are reported as leaks by LeakSanitizer; they are not ours.
export ASAN_OPTIONS=detect_leaks=0
ctest --test-dir build-asan --output-on-failure -j "$(nproc)" "$@"

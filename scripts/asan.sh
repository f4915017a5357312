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
# A debug build under the sanitizers runs the campaign tests' solver jobs and fits far slower (the
# kill -9 test's reference campaign: 3 min 20 s, beyond its 120 s safety timeout); those safety
# timeouts (never an asserted bound) scale by this (tests/campaign/campaign_test_support.hpp).
export DEFLECT_TEST_TIME_SCALE=${DEFLECT_TEST_TIME_SCALE:-10}
ctest --test-dir build-asan --output-on-failure -j "$(nproc)" "$@"

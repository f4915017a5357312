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
# The long verification runs take 10-90 min each under the sanitizers (Sod 11+ min, the time-binned
# Sedov 11 min, Noh estimated ~1 h; 60-90x their release time). DEFLECT_ASAN_QUICK=1 leaves 13 out (the
# shorter tests run the same solver paths): the other 263, about 75 min on 2 cores (2026-12-22).
long_runs="Noh implosion|Sod shock tube|Sedov-Taylor blast|time bins: Sedov|paper.s signs|solid:rings|mpi: noh|mpi: sod"
long_runs="$long_runs|kill -9 of the campaign process|slurm launcher runs|sensitivity of Delta V"
if [ "${DEFLECT_ASAN_QUICK:-0}" = 1 ]; then
  ctest --test-dir build-asan --output-on-failure -j "$(nproc)" -E "$long_runs" "$@"
else
  ctest --test-dir build-asan --output-on-failure -j "$(nproc)" "$@"
fi

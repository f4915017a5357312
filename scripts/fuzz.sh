#!/usr/bin/env bash
# libFuzzer runs of deflect's readers, with AddressSanitizer and UndefinedBehaviorSanitizer (clang):
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]      (default 600 s; targets: json_reader history_csv)
# Each target starts from its committed corpus (tests/fuzz/corpus/<target>, replayed by CTest in the
# normal build) and grows a working copy under build-fuzz/; UPDATE_CORPUS=1 merges what it found
# (minimised) back into the committed corpus. A crash leaves its input in build-fuzz/ and exits non-zero.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(json_reader history_csv)
CXX=${CXX:-clang++-14}
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
       -Isolver/include -Isolver/src $(mpicxx --showme:compile) -DOMPI_SKIP_MPICXX=1)
declare -A sources=(
  [json_reader]="solver/src/json_file.cpp solver/src/config.cpp"
  [history_csv]="solver/src/output/history_csv.cpp"
)
mkdir -p build-fuzz
status=0
for target in "${targets[@]}"; do
  binary=build-fuzz/fuzz_$target
  # shellcheck disable=SC2086
  "$CXX" "${flags[@]}" tests/fuzz/${target}_fuzz.cpp ${sources[$target]} -o "$binary"
  work=build-fuzz/corpus-$target
  mkdir -p "$work"
  cp -n tests/fuzz/corpus/$target/* "$work"/ 2>/dev/null || true
  echo "== $target: ${seconds} s"
  if ! (cd build-fuzz && "./fuzz_$target" -max_total_time="$seconds" -max_len=4096 -print_final_stats=1 \
          "corpus-$target" 2>&1 | tail -n 12); then
    status=1
  fi
  if [ "${UPDATE_CORPUS:-0}" = 1 ]; then
    "$binary" -merge=1 tests/fuzz/corpus/$target "$work" > /dev/null 2>&1
  fi
done
exit $status

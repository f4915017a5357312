#!/usr/bin/env bash
# libFuzzer runs of deflect's readers, with AddressSanitizer and UndefinedBehaviorSanitizer (clang):
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]      (default 600 s; every target below, one at a time)
# Targets: json_reader history_csv mesh run_spec campaign_config query_filter (tests/fuzz/<target>_fuzz.cpp).
# Each target starts from its committed corpus (tests/fuzz/corpus/<target>, replayed by CTest in the
# normal build) and grows a working copy under build-fuzz/; UPDATE_CORPUS=1 merges what it found
# (minimised) back into the committed corpus; BUILD_ONLY=1 builds the targets without running them. A
# crash leaves its input in build-fuzz/ and exits non-zero.
# Each target is linked from the explicit source list below; objects are kept in build-fuzz/obj and
# rebuilt when their source, or any header of the project, is newer.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(json_reader history_csv mesh run_spec campaign_config query_filter)
CXX=${CXX:-clang++-14}
includes=(-Ibuild-fuzz/generated -Isolver/include -Isolver/src -Isampling/include -Icampaign/include -Icampaign/src -Idb/include -Idb/src
          -I/usr/include/eigen3 $(mpicxx --showme:compile) -DOMPI_SKIP_MPICXX=1)
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined "${includes[@]}")
# The run-spec reader with every material reader it calls (EOS, strength, damage, porosity).
run_spec="solver/src/run/run_spec.cpp solver/src/json_file.cpp solver/src/config.cpp solver/src/numerics.cpp
  solver/src/kernel.cpp solver/src/parallel.cpp solver/src/eos.cpp $(echo solver/src/materials/*.cpp)"
# The campaign-config reader and the template check of `campaign new` (which runs the run-spec reader).
# (launcher.cpp makes every kind of launcher; tests/fuzz/unreached_stubs.cpp stands in for the
# in-process one, which would bring the whole solver, and for the commands registered beside `query`.)
campaign_config="$run_spec campaign/src/scan/config.cpp campaign/src/scan/template_check.cpp campaign/src/launch/launcher.cpp
  campaign/src/launch/launch_slurm.cpp campaign/src/launch/launch_slurm_process.cpp campaign/src/launch/launch_local.cpp
  campaign/src/launch/launcher_process.cpp $(echo sampling/src/*.cpp) tests/fuzz/unreached_stubs.cpp"
# The query filters: the command's option parser, to_query_options, run_query over the store (SQLite).
query_filter="$campaign_config campaign/src/query/query.cpp campaign/src/query/query_cli.cpp campaign/src/query/query_format.cpp
  campaign/src/rerun/rerun.cpp campaign/src/scan/campaign_faults.cpp $(echo db/src/*.cpp)"
declare -A sources=(
  [json_reader]="solver/src/json_file.cpp solver/src/config.cpp"
  [history_csv]="solver/src/output/history_csv.cpp"
  [mesh]="solver/src/impact/mesh.cpp tests/fuzz/tinyobjloader_impl.cpp"
  [run_spec]="$run_spec"
  [campaign_config]="$campaign_config"
  [query_filter]="$query_filter"
)
declare -A libraries=([query_filter]="-lsqlite3")
# Inputs up to this many bytes (a run spec or a campaign config is longer than a history or a mesh).
declare -A max_len=([run_spec]=12000 [campaign_config]=16000)
mkdir -p build-fuzz/obj build-fuzz/generated/deflect
# The db library records the deflect version in a new database (CMake writes this header in a build).
sed -e 's/@PROJECT_VERSION@/fuzz/' -e 's/@DEFLECT_GIT_REVISION@/fuzz/' cmake/version.hpp.in \
  > build-fuzz/generated/deflect/version.hpp.new
cmp -s build-fuzz/generated/deflect/version.hpp.new build-fuzz/generated/deflect/version.hpp ||
  mv build-fuzz/generated/deflect/version.hpp.new build-fuzz/generated/deflect/version.hpp
newest_header=$(find solver campaign sampling db -name '*.hpp' -printf '%T@ %p\n' | sort -n | tail -n 1 | cut -d' ' -f2)
status=0
for target in "${targets[@]}"; do
  binary=build-fuzz/fuzz_$target
  objects=()
  for source in tests/fuzz/${target}_fuzz.cpp ${sources[$target]}; do
    object=build-fuzz/obj/${source//\//_}.o
    if [ ! -e "$object" ] || [ "$source" -nt "$object" ] || [ "$newest_header" -nt "$object" ]; then
      "$CXX" "${flags[@]}" -c "$source" -o "$object"
    fi
    objects+=("$object")
  done
  # shellcheck disable=SC2086
  "$CXX" "${flags[@]}" "${objects[@]}" ${libraries[$target]:-} -o "$binary"
  [ "${BUILD_ONLY:-0}" = 1 ] && continue
  work=build-fuzz/corpus-$target
  mkdir -p "$work"
  cp -n tests/fuzz/corpus/$target/* "$work"/ 2>/dev/null || true
  echo "== $target: ${seconds} s"
  if ! (cd build-fuzz && "./fuzz_$target" -max_total_time="$seconds" -max_len="${max_len[$target]:-4096}" \
          -print_final_stats=1 "corpus-$target" 2>&1 | tail -n 12); then
    status=1
  fi
  if [ "${UPDATE_CORPUS:-0}" = 1 ]; then
    "$binary" -merge=1 -max_len="${max_len[$target]:-4096}" tests/fuzz/corpus/$target "$work" > /dev/null 2>&1
  fi
done
exit $status

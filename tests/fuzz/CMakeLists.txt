# Fuzz targets (libFuzzer entry points). scripts/fuzz.sh builds them with clang and -fsanitize=fuzzer;
# here each is linked with a replay driver, and CTest runs it over its committed corpus.
set(solver_targets json_reader history_csv mesh run_spec)
set(campaign_targets campaign_config query_filter)
foreach(target ${solver_targets} ${campaign_targets})
  add_executable(fuzz_replay_${target} ${target}_fuzz.cpp replay_main.cpp)
  if(target IN_LIST campaign_targets)
    target_link_libraries(fuzz_replay_${target} PRIVATE deflect::campaign deflect_warnings)
  else()
    target_link_libraries(fuzz_replay_${target} PRIVATE deflect::solver deflect_warnings)
  endif()
  add_test(NAME "fuzz: ${target} corpus replays clean"
           COMMAND fuzz_replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
endforeach()

# Fuzz targets (libFuzzer entry points). scripts/fuzz.sh builds them with clang and -fsanitize=fuzzer;
# here each is linked with a replay driver, and CTest runs it over its committed corpus.
foreach(target json_reader history_csv)
  add_executable(fuzz_replay_${target} ${target}_fuzz.cpp replay_main.cpp)
  target_link_libraries(fuzz_replay_${target} PRIVATE deflect::solver deflect_warnings)
  add_test(NAME "fuzz: ${target} corpus replays clean"
           COMMAND fuzz_replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
endforeach()

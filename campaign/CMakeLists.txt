# deflect::campaign — composes every other library; owns the `deflect` executable. Sources by role:
# src/scan (the scan loop: planning, monitoring, early stop, ingestion, the success rule),
# src/launch (inprocess, local, Slurm), src/query (query, analyze, status), src/report (report,
# slices, show), src/rerun, src/cli (the command line and the demo).
file(GLOB_RECURSE DEFLECT_CAMPAIGN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER DEFLECT_CAMPAIGN_SOURCES EXCLUDE REGEX ".*/src/cli/main\\.cpp$")
add_library(deflect_campaign ${DEFLECT_CAMPAIGN_SOURCES})
add_library(deflect::campaign ALIAS deflect_campaign)
target_include_directories(deflect_campaign PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(deflect_campaign
  PUBLIC deflect::solver deflect::sampling deflect::surrogate deflect::extrapolate deflect::db
         CLI11::CLI11 nlohmann_json::nlohmann_json
  PRIVATE deflect_version deflect_warnings)

add_executable(deflect src/cli/main.cpp)
target_link_libraries(deflect PRIVATE deflect_campaign deflect_version deflect_warnings)
# The executable sits at the top of the build tree so the README's commands stay short.
set_target_properties(deflect PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

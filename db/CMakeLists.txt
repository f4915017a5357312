# deflect::db — a leaf library: it includes no other deflect library.
file(GLOB_RECURSE DEFLECT_DB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(deflect_db ${DEFLECT_DB_SOURCES})
add_library(deflect::db ALIAS deflect_db)
target_include_directories(deflect_db PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(deflect_db PUBLIC SQLite::SQLite3 nlohmann_json::nlohmann_json
                      PRIVATE deflect_version deflect_warnings)

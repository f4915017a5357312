# deflect::sampling — a leaf library: it includes no other deflect library.
file(GLOB_RECURSE DEFLECT_SAMPLING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT DEFLECT_SAMPLING_SOURCES)
  # Header-only until its first source lands.
  add_library(deflect_sampling INTERFACE)
  add_library(deflect::sampling ALIAS deflect_sampling)
  target_include_directories(deflect_sampling INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  return()
endif()
add_library(deflect_sampling ${DEFLECT_SAMPLING_SOURCES})
add_library(deflect::sampling ALIAS deflect_sampling)
target_include_directories(deflect_sampling PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(deflect_sampling PUBLIC Eigen3::Eigen nanoflann_headers nlohmann_json::nlohmann_json PRIVATE deflect_warnings)

# deflect::extrapolate — a leaf library: it includes no other deflect library.
file(GLOB_RECURSE DEFLECT_EXTRAPOLATE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT DEFLECT_EXTRAPOLATE_SOURCES)
  # Header-only until its first source lands.
  add_library(deflect_extrapolate INTERFACE)
  add_library(deflect::extrapolate ALIAS deflect_extrapolate)
  target_include_directories(deflect_extrapolate INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  return()
endif()
add_library(deflect_extrapolate ${DEFLECT_EXTRAPOLATE_SOURCES})
add_library(deflect::extrapolate ALIAS deflect_extrapolate)
target_include_directories(deflect_extrapolate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(deflect_extrapolate PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE deflect_warnings)

# deflect::surrogate — a leaf library: it includes no other deflect library.
file(GLOB_RECURSE DEFLECT_SURROGATE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT DEFLECT_SURROGATE_SOURCES)
  # Header-only until its first source lands.
  add_library(deflect_surrogate INTERFACE)
  add_library(deflect::surrogate ALIAS deflect_surrogate)
  target_include_directories(deflect_surrogate INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  return()
endif()
add_library(deflect_surrogate ${DEFLECT_SURROGATE_SOURCES})
add_library(deflect::surrogate ALIAS deflect_surrogate)
target_include_directories(deflect_surrogate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(deflect_surrogate PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE deflect_warnings)

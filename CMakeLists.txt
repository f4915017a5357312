cmake_minimum_required(VERSION 3.25)
project(deflect VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Inverse studies of asteroid kinetic impacts: embedded SPH solver + adaptive campaign manager")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DEFLECT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DEFLECT_WERROR "Treat warnings as errors" OFF)
option(DEFLECT_BUILD_TESTS "Build the Catch2 test suite" ON)
option(DEFLECT_BUILD_BENCH "Build the benchmarks in bench/" ON)

# Warnings and sanitizers apply to project targets only (through this interface target),
# never to third-party headers, which are included as SYSTEM.
add_library(deflect_warnings INTERFACE)
target_compile_options(deflect_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${DEFLECT_WERROR}>:-Werror>)
if(DEFLECT_SANITIZE)
  target_compile_options(deflect_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(deflect_warnings INTERFACE -fsanitize=address,undefined)
  target_sources(deflect_warnings INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/cmake/asan_defaults.cpp)
endif()

find_package(MPI REQUIRED COMPONENTS C)
# Threads inside a rank (hybrid MPI x OpenMP): GCC's libgomp, part of the compiler.
find_package(OpenMP REQUIRED COMPONENTS CXX)
# The deprecated MPI C++ bindings would otherwise be pulled in by <mpi.h> in C++ sources.
add_compile_definitions(OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
set(HDF5_PREFER_PARALLEL ON)
find_package(HDF5 REQUIRED COMPONENTS C)
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "deflect needs the MPI-parallel HDF5 (Debian: libhdf5-openmpi-dev)")
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tinyobjloader REQUIRED)
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)
add_library(nanoflann_headers INTERFACE)
target_include_directories(nanoflann_headers SYSTEM INTERFACE ${NANOFLANN_INCLUDE_DIR})

# Version and git revision baked into every output file's metadata.
execute_process(COMMAND git describe --always --dirty --abbrev=12
                WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE DEFLECT_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT DEFLECT_GIT_REVISION)
  set(DEFLECT_GIT_REVISION "unknown")
endif()
configure_file(cmake/version.hpp.in ${CMAKE_BINARY_DIR}/generated/deflect/version.hpp @ONLY)
add_library(deflect_version INTERFACE)
target_include_directories(deflect_version INTERFACE ${CMAKE_BINARY_DIR}/generated)

# Leaf libraries first; campaign/ composes them (the one-way rule of docs/architecture).
add_subdirectory(solver)
add_subdirectory(sampling)
add_subdirectory(surrogate)
add_subdirectory(extrapolate)
add_subdirectory(db)
add_subdirectory(campaign)

if(DEFLECT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DEFLECT_BUILD_BENCH)
  add_subdirectory(bench)
endif()

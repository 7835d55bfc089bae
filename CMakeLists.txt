cmake_minimum_required(VERSION 3.25)
project(covplan VERSION 0.1.0 LANGUAGES CXX)

# Release unless the caller says otherwise: the planner is numeric code and Debug is 10x slower.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(COVPLAN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(COVPLAN_BUILD_BENCH "Build the benchmarks in bench/" ON)
set(COVPLAN_SANITIZE "" CACHE STRING "Build with sanitizers: address,undefined or thread")

if(COVPLAN_SANITIZE)
  # Undefined behaviour stops the test that hit it instead of printing and going on.
  add_compile_options(-fsanitize=${COVPLAN_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${COVPLAN_SANITIZE})
  # For code that must behave otherwise under a sanitizer (the converter's address-space limit).
  add_compile_definitions(COVPLAN_SANITIZED=1)
  if(COVPLAN_SANITIZE MATCHES "thread")
    # Parallel loops run serially under TSan: core/util/parallel_for.h says why.
    add_compile_definitions(COVPLAN_TSAN=1)
  endif()
endif()

# libFuzzer targets in fuzz/ (clang): every library of ours instrumented for coverage, ASan and
# UBSan; only the fuzz executables link libFuzzer's main.
option(COVPLAN_BUILD_FUZZERS "Build the libFuzzer targets (clang only)" OFF)
if(COVPLAN_BUILD_FUZZERS)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(COVPLAN_SANITIZED=1)
endif()

# Warnings are errors on our own code only; third-party headers come in as SYSTEM includes.
set(COVPLAN_WARNINGS -Wall -Wextra -Werror)
if(COVPLAN_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 under -fsanitize=address reports maybe-uninitialized inside libstdc++'s <regex>.
  list(APPEND COVPLAN_WARNINGS -Wno-maybe-uninitialized)
endif()

# --- dependencies (Debian 12 packages; scripts/install-deps.sh installs them) ----------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(assimp REQUIRED)
find_package(EXPAT REQUIRED)
find_package(octomap REQUIRED)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(absl REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# User-supplied target patterns: linear-time matching (no backtracking blow-up).
pkg_check_modules(RE2 REQUIRED IMPORTED_TARGET re2)
# PCL: only the components the voxel filter needs ('io' would pull in VTK).
find_package(PCL 1.13 REQUIRED COMPONENTS common filters)

find_path(RECAST_INCLUDE_DIR Recast.h PATH_SUFFIXES recastnavigation REQUIRED)
find_library(RECAST_LIBRARY Recast REQUIRED)
find_library(DETOUR_LIBRARY Detour REQUIRED)
find_library(DETOUR_TILE_CACHE_LIBRARY DetourTileCache REQUIRED)
add_library(recast_detour INTERFACE)
target_include_directories(recast_detour SYSTEM INTERFACE ${RECAST_INCLUDE_DIR})
target_link_libraries(recast_detour INTERFACE ${RECAST_LIBRARY} ${DETOUR_TILE_CACHE_LIBRARY}
  ${DETOUR_LIBRARY})

add_library(octomap_lib INTERFACE)
target_include_directories(octomap_lib SYSTEM INTERFACE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(octomap_lib INTERFACE ${OCTOMAP_LIBRARIES})

# --- the API / data contracts ------------------------------------------------------------------
add_subdirectory(proto)

# --- the planner library -------------------------------------------------------------------------
add_subdirectory(core)

# --- front ends -----------------------------------------------------------------------------------
add_subdirectory(server)
add_subdirectory(client)

if(COVPLAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(COVPLAN_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(COVPLAN_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

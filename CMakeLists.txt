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

# Warnings on our own code only; third-party headers come in as SYSTEM includes. CI makes them
# errors (.ci/run sets COVPLAN_WERROR=ON); a user's newer compiler with new warnings still builds.
option(COVPLAN_WERROR "Treat warnings in covplan's own code as errors" OFF)
set(COVPLAN_WARNINGS -Wall -Wextra)
if(COVPLAN_WERROR)
  list(APPEND COVPLAN_WARNINGS -Werror)
endif()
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
find_package(prometheus-cpp REQUIRED COMPONENTS core)
find_package(nlohmann_json 3 REQUIRED)
find_package(TinyGLTF REQUIRED)  # Debian's libtinygltf-dev: a shared library (README.Debian)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# User-supplied target patterns: linear-time matching (no backtracking blow-up).
pkg_check_modules(RE2 REQUIRED IMPORTED_TARGET re2)
# cairo (libcairo2-dev): the storey maps' drawing and text (core/util/canvas.h).
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# COIN-OR CBC (coinor-libcbc-dev): the mip viewpoint selector's integer programs.
pkg_check_modules(CBC REQUIRED IMPORTED_TARGET cbc)
pkg_check_modules(PROJ REQUIRED IMPORTED_TARGET proj)  # GeoJSON from IfcMapConversion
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

# covplan_headers(TARGET PUBLIC|PRIVATE PATH...): PATHs (folders or files of the source tree) are
# TARGET's headers, and only targets that link TARGET can include them (by their source-root
# path, "core/model/navmesh.h"). Each target's include folder, include/<target>/ in the build
# tree, holds links to its own PATHs alone, so including a header of a library the target does
# not link is a compile error rather than a link error or a silent dependency.
function(covplan_headers target visibility)
  set(root ${PROJECT_BINARY_DIR}/include/${target})
  foreach(path ${ARGN})
    if(NOT EXISTS ${PROJECT_SOURCE_DIR}/${path})
      message(FATAL_ERROR "covplan_headers(${target}): ${path} is not in the source tree")
    endif()
    get_filename_component(parent ${root}/${path} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${path} ${root}/${path} SYMBOLIC)
  endforeach()
  target_include_directories(${target} ${visibility} $<BUILD_INTERFACE:${root}>)
endfunction()

# The build tree is laid out as an installed one for what the binaries read at run time:
# <build>/share/covplan/data (robot and sensor profiles) and <build>/share/covplan/ifc (the IFC
# reader, whose web-ifc module Node finds from the script's real path in the checkout). A binary
# in <build>/<folder>/ finds them at <exe>/../share/covplan, as an installed one in <prefix>/bin.
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/share/covplan/ifc)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/data ${PROJECT_BINARY_DIR}/share/covplan/data SYMBOLIC)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/core/model/ifc/ifc_export.js
     ${PROJECT_BINARY_DIR}/share/covplan/ifc/ifc_export.js SYMBOLIC)
# <build>/share/covplan/viewer: the server's viewer page and script, and three.js (npm ci).
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/share/covplan/viewer)
foreach(file index.html viewer.js)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/server/viewer/${file}
       ${PROJECT_BINARY_DIR}/share/covplan/viewer/${file} SYMBOLIC)
endforeach()
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/node_modules/three
     ${PROJECT_BINARY_DIR}/share/covplan/viewer/three SYMBOLIC)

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

# --- install: cmake --install <build> --prefix <prefix> ----------------------------------------
# <prefix>/bin: the four programs; <prefix>/share/covplan: what they read at run time, found
# relative to <prefix>/bin (core/model/profile_loader.h, core/model/ifc_loader.h).
include(GNUInstallDirs)
install(TARGETS covplan-server covplan-convert covplan covplan-robot
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY data/robots data/sensors DESTINATION ${CMAKE_INSTALL_DATADIR}/covplan/data)
install(FILES data/artificial_building.obj DESTINATION ${CMAKE_INSTALL_DATADIR}/covplan/data)
install(FILES core/model/ifc/ifc_export.js DESTINATION ${CMAKE_INSTALL_DATADIR}/covplan/ifc)
# web-ifc (npm ci, pinned by package-lock.json) goes beside the reader; without it an installed
# covplan reads meshes but reports IFC as unavailable.
if(EXISTS ${PROJECT_SOURCE_DIR}/node_modules/web-ifc)
  install(DIRECTORY node_modules/web-ifc
          DESTINATION ${CMAKE_INSTALL_DATADIR}/covplan/ifc/node_modules)
else()
  message(WARNING "node_modules/web-ifc is missing (npm ci): the install will not read IFC")
endif()
# The viewer (server/viewer_http.h): its page and script, and the three.js modules it serves.
install(FILES server/viewer/index.html server/viewer/viewer.js
        DESTINATION ${CMAKE_INSTALL_DATADIR}/covplan/viewer)
if(EXISTS ${PROJECT_SOURCE_DIR}/node_modules/three)
  install(FILES node_modules/three/build/three.module.js node_modules/three/build/three.core.js
          node_modules/three/LICENSE
          DESTINATION ${CMAKE_INSTALL_DATADIR}/covplan/viewer/three/build)
  foreach(addon loaders/GLTFLoader.js utils/BufferGeometryUtils.js utils/SkeletonUtils.js
          controls/OrbitControls.js)
    get_filename_component(folder ${addon} DIRECTORY)
    install(FILES node_modules/three/examples/jsm/${addon}
            DESTINATION ${CMAKE_INSTALL_DATADIR}/covplan/viewer/three/examples/jsm/${folder})
  endforeach()
else()
  message(WARNING "node_modules/three is missing (npm ci): the install's viewer will not load")
endif()

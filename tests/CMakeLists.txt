find_package(GTest REQUIRED)
# yaml-cpp (libyaml-cpp-dev): the tests read the robot exports as ROS tools do.
find_package(yaml-cpp REQUIRED)
# Third-party buildings stay outside the repository, in ../shared/models beside the checkout.
get_filename_component(COVPLAN_SHARED_MODELS_DIR "${PROJECT_SOURCE_DIR}/../shared/models" ABSOLUTE)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
include(GoogleTest)

# The tests' helpers (tests/support/): meshes built in code, the shared buildings' paths, scratch
# folders, the real server as a child process. Compiled once for every test executable.
add_library(covplan_test_support STATIC support/test_meshes.cc)
covplan_headers(covplan_test_support PUBLIC tests/support)
target_compile_options(covplan_test_support PRIVATE ${COVPLAN_WARNINGS})
# Each build tree has its own scratch folder for FreshDir, so two builds testing at once (a
# sanitizer build beside the normal one) never share one.
set(COVPLAN_TEST_DEFINITIONS COVPLAN_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  COVPLAN_SHARED_MODELS_DIR="${COVPLAN_SHARED_MODELS_DIR}"
  COVPLAN_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
target_compile_definitions(covplan_test_support PRIVATE ${COVPLAN_TEST_DEFINITIONS})
target_link_libraries(covplan_test_support PUBLIC covplan_model GTest::gtest)

# covplan_test(NAME SOURCES ... LIBS ... [SERVER] [LABEL l]): one GoogleTest executable per
# module (keeps link time low), tests discovered individually by CTest. SERVER passes the paths
# of covplan-server and covplan for tests that start the real server (support/server_process.h).
function(covplan_test name)
  cmake_parse_arguments(T "SERVER" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_compile_options(${name} PRIVATE ${COVPLAN_WARNINGS})
  target_compile_definitions(${name} PRIVATE ${COVPLAN_TEST_DEFINITIONS})
  target_link_libraries(${name} PRIVATE ${T_LIBS} covplan_test_support GTest::gtest_main)
  if(T_SERVER)
    target_compile_definitions(${name} PRIVATE
      COVPLAN_SERVER_BIN="$<TARGET_FILE:covplan-server>" COVPLAN_CLI_BIN="$<TARGET_FILE:covplan>")
    add_dependencies(${name} covplan-server covplan)
  endif()
  if(T_LABEL)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${T_LABEL})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

covplan_test(covplan_util_tests
  SOURCES unit/util/sha256_test.cc unit/util/file_io_test.cc unit/util/byte_io_test.cc
          unit/util/stages_test.cc
  LIBS covplan_util)

covplan_test(covplan_model_tests
  SOURCES
    unit/model/mesh_loader_test.cc
    unit/model/ifc_loader_test.cc
    unit/model/frame_check_test.cc
    unit/model/mesh_formats_test.cc
    unit/model/mesh_validate_test.cc
    unit/model/mesh_transform_test.cc
    unit/model/building_generator_test.cc
    unit/model/storey_detector_test.cc
    unit/model/target_test.cc
    unit/model/triangle_box_overlap_test.cc
    unit/model/flood_fill_test.cc
    unit/model/convex_cut_test.cc
    unit/model/occupancy_builder_test.cc
    unit/model/distance_field_test.cc
    unit/model/navmesh_test.cc
    unit/model/ray_scene_test.cc
    unit/model/bundle_store_test.cc
    unit/model/profile_loader_test.cc
  LIBS covplan_model assimp::assimp)

# PCL's UniformSampling, the voxel filter's reference, in an object library of its own: PCL
# headers are slow to compile and need PCL's definitions.
add_library(covplan_pcl_reference OBJECT support/pcl_uniform_sampling.cc)
target_include_directories(covplan_pcl_reference PRIVATE ${PROJECT_BINARY_DIR}/include/covplan_test_support)
target_include_directories(covplan_pcl_reference SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(covplan_pcl_reference PRIVATE ${PCL_DEFINITIONS})
target_compile_options(covplan_pcl_reference PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_pcl_reference PRIVATE Eigen3::Eigen)
target_sources(covplan_model_tests PRIVATE $<TARGET_OBJECTS:covplan_pcl_reference>)
target_link_libraries(covplan_model_tests PRIVATE ${PCL_LIBRARIES})

# The bundle decoders' regression corpus (tests/data/fuzz/bundle_codec/).
covplan_test(covplan_fuzz_regression_tests
  SOURCES unit/model/fuzz_regression_test.cc
  LIBS covplan_model)
target_compile_definitions(covplan_fuzz_regression_tests PRIVATE
  COVPLAN_SOURCE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

covplan_test(covplan_viewpoints_tests
  SOURCES
    unit/viewpoints/candidate_generator_test.cc
    unit/viewpoints/candidate_refinement_test.cc
    unit/viewpoints/cover_test.cc
    unit/viewpoints/fibonacci_sphere_test.cc
    unit/viewpoints/self_occlusion_mask_test.cc
    unit/viewpoints/sensor_model_test.cc
    unit/viewpoints/set_cover_test.cc
    unit/viewpoints/slab_cull_test.cc
    unit/viewpoints/visibility_test.cc
    unit/viewpoints/visibility_sets_test.cc
    unit/viewpoints/radix_sort_test.cc
    unit/viewpoints/target_grid_test.cc
  LIBS covplan_viewpoints TBB::tbb)

covplan_test(covplan_route_tests
  SOURCES
    unit/plan/plan_builder_test.cc
    unit/plan/plan_map_test.cc
    unit/plan/geo_export_test.cc
    unit/plan/plan_scene_test.cc
    unit/plan/robot_exports_test.cc
    unit/plan/unreachable_diagnosis_test.cc
    unit/route/route_test.cc
    unit/route/tsp_test.cc
  LIBS covplan_route covplan_plan covplan_execution yaml-cpp TinyGLTF::TinyGLTF PkgConfig::PROJ
       nlohmann_json::nlohmann_json)
covplan_headers(covplan_route_tests PRIVATE tests/unit/plan/artificial_plan.h)

# Whole plans on the real buildings of ../shared/models (label "buildings": the sanitizer step
# leaves them out, they take about a minute and a half in a Release build).
covplan_test(covplan_building_tests LABEL buildings
  SOURCES unit/plan/building_plan_test.cc
  LIBS covplan_plan)

covplan_test(covplan_execution_tests
  SOURCES unit/execution/route_monitor_test.cc unit/execution/execution_session_test.cc
  LIBS covplan_execution covplan_plan)

# The converter's process boundary (crash, hang, exit code), with /bin/sh children.
covplan_test(covplan_child_process_tests
  SOURCES unit/util/child_process_test.cc
  LIBS covplan_util covplan_model)

# The docs against the code (docs/plan-options.md, docs/api.md's error reasons).
covplan_test(covplan_docs_tests
  SOURCES unit/docs/api_docs_test.cc
  LIBS covplan_viewpoints covplan_route covplan_model covplan_service_proto)

# The server's parts in one process (the managers over a real job store and bundle cache).
# A PostgreSQL server the tests start themselves (support/postgres_server.h), for the job
# store's PostgreSQL backend: Debian's postgresql-15 binaries, libpq to make databases.
find_package(PostgreSQL REQUIRED)
add_library(covplan_test_postgres STATIC support/postgres_server.cc)
target_compile_options(covplan_test_postgres PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_test_postgres PUBLIC PostgreSQL::PostgreSQL absl::status absl::strings)
covplan_headers(covplan_test_postgres PUBLIC tests/support)

covplan_test(covplan_server_unit_tests
  SOURCES unit/server/model_manager_test.cc unit/server/api_error_test.cc
          unit/server/job_store_migration_test.cc unit/server/job_store_test.cc
  LIBS covplan_server_lib covplan_test_postgres SQLite::SQLite3)

# The service and the robots: the real server binary and the real client libraries over
# loopback.
covplan_test(covplan_server_tests SERVER LABEL integration
  SOURCES integration/server_test.cc
  LIBS covplan_remote covplan_plan)

covplan_test(covplan_auth_tests SERVER LABEL integration
  SOURCES integration/auth_test.cc
  LIBS covplan_robot covplan_remote covplan_model)

covplan_test(covplan_tls_tests SERVER LABEL integration
  SOURCES integration/tls_test.cc
  LIBS covplan_robot covplan_remote covplan_model)

covplan_test(covplan_malformed_requests_tests SERVER LABEL integration
  SOURCES integration/malformed_requests_test.cc
  LIBS covplan_remote covplan_model)
target_compile_definitions(covplan_malformed_requests_tests PRIVATE
  COVPLAN_SOURCE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

covplan_test(covplan_api_contract_tests SERVER LABEL integration
  SOURCES integration/api_contract_test.cc
  LIBS covplan_remote covplan_model)

covplan_test(covplan_hardening_tests SERVER LABEL integration
  SOURCES integration/hardening_test.cc
  LIBS covplan_robot covplan_remote covplan_model)

covplan_test(covplan_observability_tests SERVER LABEL integration
  SOURCES integration/observability_test.cc
  LIBS covplan_remote covplan_model PkgConfig::HTTPLIB)

# The viewer in Debian's Chromium (scripts/install-deps.sh installs it).
find_program(COVPLAN_CHROMIUM_BIN chromium PATHS /usr/bin)
if(NOT COVPLAN_CHROMIUM_BIN)
  set(COVPLAN_CHROMIUM_BIN /usr/bin/chromium)  # the test fails and names what is missing
endif()
covplan_test(covplan_viewer_tests SERVER LABEL integration
  SOURCES integration/viewer_test.cc
  LIBS covplan_robot covplan_remote covplan_model PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
target_compile_definitions(covplan_viewer_tests PRIVATE
  COVPLAN_CHROMIUM="${COVPLAN_CHROMIUM_BIN}" COVPLAN_ARTIFACT_DIR="${PROJECT_BINARY_DIR}/artifacts"
  COVPLAN_VIEWER_CHECK_JS="${CMAKE_CURRENT_SOURCE_DIR}/integration/viewer_check.js"
  COVPLAN_VALIDATE_GLB_JS="${CMAKE_CURRENT_SOURCE_DIR}/integration/validate_glb.js")

# covplan-server on a PostgreSQL job store the test starts itself.
covplan_test(covplan_postgres_store_tests SERVER LABEL integration
  SOURCES integration/postgres_store_test.cc
  LIBS covplan_robot covplan_remote covplan_model covplan_test_postgres)

covplan_test(covplan_execution_integration_tests SERVER LABEL integration
  SOURCES integration/execution_test.cc
  LIBS covplan_robot covplan_remote covplan_execution)

# The CLI end to end: generate, convert (cold, then a cache hit), bad input exits non-zero.
add_test(NAME cli.convert_artificial
  COMMAND ${CMAKE_COMMAND} -DCOVPLAN=$<TARGET_FILE:covplan> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli
          -DDATA=${PROJECT_SOURCE_DIR}/data -DTEST_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data
          -P ${CMAKE_CURRENT_SOURCE_DIR}/integration/cli_convert.cmake)

if(TARGET covplan_python_stubs)
  add_test(NAME integration.python_example
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/python_example.sh
            $<TARGET_FILE:covplan-server> $<TARGET_FILE:covplan> ${PROJECT_BINARY_DIR}/python
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/python_example)
  set_tests_properties(integration.python_example PROPERTIES LABELS integration TIMEOUT 300)
endif()

add_test(NAME integration.remote_cli_and_robot
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/remote_cli_and_robot.sh
          $<TARGET_FILE:covplan-server> $<TARGET_FILE:covplan> $<TARGET_FILE:covplan-robot>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/remote_cli_and_robot)
set_tests_properties(integration.remote_cli_and_robot PROPERTIES LABELS integration TIMEOUT 300)


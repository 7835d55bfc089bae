find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per module keeps link time low; tests are discovered individually by CTest.
add_executable(covplan_util_tests
  unit/util/sha256_test.cc
  unit/util/file_io_test.cc
  unit/util/byte_io_test.cc
)
target_include_directories(covplan_util_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(covplan_util_tests PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_util_tests PRIVATE covplan_util GTest::gtest_main)
gtest_discover_tests(covplan_util_tests DISCOVERY_TIMEOUT 60)

add_executable(covplan_model_tests
  unit/model/test_meshes.cc
  unit/model/mesh_loader_test.cc
  unit/model/mesh_formats_test.cc
  unit/model/mesh_validate_test.cc
  unit/model/mesh_transform_test.cc
  unit/model/building_generator_test.cc
  unit/model/storey_detector_test.cc
  unit/model/target_test.cc
  unit/model/triangle_box_overlap_test.cc
  unit/model/flood_fill_test.cc
  unit/model/occupancy_builder_test.cc
  unit/model/distance_field_test.cc
  unit/model/navmesh_test.cc
  unit/model/ray_scene_test.cc
  unit/model/bundle_store_test.cc
  unit/model/profile_loader_test.cc
)
target_include_directories(covplan_model_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(covplan_model_tests PRIVATE ${COVPLAN_WARNINGS})
target_compile_definitions(covplan_model_tests PRIVATE
  COVPLAN_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(covplan_model_tests PRIVATE covplan_model assimp::assimp GTest::gtest_main)
gtest_discover_tests(covplan_model_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "COVPLAN_DATA_DIR=${PROJECT_SOURCE_DIR}/data")

# The CLI end to end: generate, convert (cold, then a cache hit), bad input exits non-zero.
add_test(NAME cli.convert_artificial
  COMMAND ${CMAKE_COMMAND} -DCOVPLAN=$<TARGET_FILE:covplan> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli
          -DDATA=${PROJECT_SOURCE_DIR}/data -P ${CMAKE_CURRENT_SOURCE_DIR}/integration/cli_convert.cmake)

add_executable(covplan_viewpoints_tests
  unit/model/test_meshes.cc
  unit/viewpoints/candidate_generator_test.cc
  unit/viewpoints/fibonacci_sphere_test.cc
  unit/viewpoints/self_occlusion_mask_test.cc
  unit/viewpoints/sensor_model_test.cc
  unit/viewpoints/set_cover_test.cc
  unit/viewpoints/visibility_test.cc
)
target_include_directories(covplan_viewpoints_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(covplan_viewpoints_tests PRIVATE ${COVPLAN_WARNINGS})
target_compile_definitions(covplan_viewpoints_tests PRIVATE
  COVPLAN_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(covplan_viewpoints_tests PRIVATE covplan_viewpoints TBB::tbb GTest::gtest_main)
gtest_discover_tests(covplan_viewpoints_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "COVPLAN_DATA_DIR=${PROJECT_SOURCE_DIR}/data")

add_executable(covplan_route_tests
  unit/model/test_meshes.cc
  unit/plan/plan_builder_test.cc
  unit/route/route_test.cc
  unit/route/tsp_test.cc
)
target_include_directories(covplan_route_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(covplan_route_tests PRIVATE ${COVPLAN_WARNINGS})
target_compile_definitions(covplan_route_tests PRIVATE
  COVPLAN_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(covplan_route_tests PRIVATE covplan_route covplan_plan GTest::gtest_main)
gtest_discover_tests(covplan_route_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "COVPLAN_DATA_DIR=${PROJECT_SOURCE_DIR}/data")

# The service: the real server binary and the real client library over loopback.
add_executable(covplan_server_tests
  unit/model/test_meshes.cc
  integration/server_test.cc
)
target_include_directories(covplan_server_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(covplan_server_tests PRIVATE ${COVPLAN_WARNINGS})
target_compile_definitions(covplan_server_tests PRIVATE
  COVPLAN_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  COVPLAN_SERVER_BIN="$<TARGET_FILE:covplan-server>"
  COVPLAN_CLI_BIN="$<TARGET_FILE:covplan>")
target_link_libraries(covplan_server_tests PRIVATE covplan_remote covplan_plan GTest::gtest_main)
add_dependencies(covplan_server_tests covplan-server covplan)
gtest_discover_tests(covplan_server_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "COVPLAN_DATA_DIR=${PROJECT_SOURCE_DIR}/data" LABELS integration)

if(TARGET covplan_python_stubs)
  add_test(NAME integration.python_example
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/python_example.sh
            $<TARGET_FILE:covplan-server> $<TARGET_FILE:covplan> ${PROJECT_BINARY_DIR}/python
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/python_example)
  set_tests_properties(integration.python_example PROPERTIES LABELS integration TIMEOUT 300)
endif()

add_executable(covplan_execution_tests
  unit/model/test_meshes.cc
  unit/execution/route_monitor_test.cc
)
target_include_directories(covplan_execution_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(covplan_execution_tests PRIVATE ${COVPLAN_WARNINGS})
target_compile_definitions(covplan_execution_tests PRIVATE
  COVPLAN_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(covplan_execution_tests PRIVATE covplan_execution covplan_plan GTest::gtest_main)
gtest_discover_tests(covplan_execution_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "COVPLAN_DATA_DIR=${PROJECT_SOURCE_DIR}/data")

add_executable(covplan_execution_integration_tests
  unit/model/test_meshes.cc
  integration/execution_test.cc
)
target_include_directories(covplan_execution_integration_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(covplan_execution_integration_tests PRIVATE ${COVPLAN_WARNINGS})
target_compile_definitions(covplan_execution_integration_tests PRIVATE
  COVPLAN_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  COVPLAN_SERVER_BIN="$<TARGET_FILE:covplan-server>"
  COVPLAN_CLI_BIN="$<TARGET_FILE:covplan>")
target_link_libraries(covplan_execution_integration_tests PRIVATE covplan_robot covplan_remote
  covplan_model GTest::gtest_main)
add_dependencies(covplan_execution_integration_tests covplan-server covplan)
gtest_discover_tests(covplan_execution_integration_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "COVPLAN_DATA_DIR=${PROJECT_SOURCE_DIR}/data" LABELS integration)

add_test(NAME integration.robot_simulate
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/robot_simulate.sh
          $<TARGET_FILE:covplan-server> $<TARGET_FILE:covplan> $<TARGET_FILE:covplan-robot>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/robot_simulate)
set_tests_properties(integration.robot_simulate PROPERTIES LABELS integration TIMEOUT 300)

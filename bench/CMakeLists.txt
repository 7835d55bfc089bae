# Google Benchmark drives the benchmarks that time loops (visibility_bench).
find_package(benchmark REQUIRED)
add_executable(covplan_convert_bench convert_bench.cc)
target_compile_options(covplan_convert_bench PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_convert_bench PRIVATE covplan_model)

add_executable(covplan_visibility_bench visibility_bench.cc)
target_compile_options(covplan_visibility_bench PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_visibility_bench PRIVATE covplan_viewpoints embree TBB::tbb
  benchmark::benchmark)

add_executable(covplan_paper_scenarios paper_scenarios.cc)
target_compile_options(covplan_paper_scenarios PRIVATE ${COVPLAN_WARNINGS})
get_filename_component(COVPLAN_SHARED_MODELS_DIR "${PROJECT_SOURCE_DIR}/../shared/models" ABSOLUTE)
target_compile_definitions(covplan_paper_scenarios PRIVATE
  COVPLAN_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  COVPLAN_SHARED_MODELS_DIR="${COVPLAN_SHARED_MODELS_DIR}")
target_link_libraries(covplan_paper_scenarios PRIVATE covplan_plan)

# Benchmarks of the service: they start the real server (bench_server.h) and talk to it.
function(covplan_service_bench name source)
  add_executable(${name} ${source})
  covplan_headers(${name} PRIVATE bench/bench_server.h tests/support/port_file.h)
  target_compile_options(${name} PRIVATE ${COVPLAN_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    COVPLAN_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    COVPLAN_SERVER_BIN="$<TARGET_FILE:covplan-server>"
    COVPLAN_CLI_BIN="$<TARGET_FILE:covplan>")
  target_link_libraries(${name} PRIVATE ${ARGN})
  add_dependencies(${name} covplan-server covplan)
endfunction()

covplan_service_bench(covplan_service_bench service_bench.cc covplan_remote covplan_plan)
covplan_service_bench(covplan_execution_bench execution_bench.cc
  covplan_robot covplan_remote covplan_model)
covplan_service_bench(covplan_load_bench load_bench.cc covplan_robot covplan_remote covplan_model)
# Replicas on one PostgreSQL store: it starts PostgreSQL as the tests do (needs the tests).
if(TARGET covplan_test_postgres)
  covplan_service_bench(covplan_replicas_bench replicas_bench.cc covplan_remote covplan_model
    covplan_test_postgres)
endif()

add_executable(covplan_obstacle_scenarios obstacle_scenarios.cc)
target_compile_options(covplan_obstacle_scenarios PRIVATE ${COVPLAN_WARNINGS})
target_compile_definitions(covplan_obstacle_scenarios PRIVATE
  COVPLAN_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  COVPLAN_SHARED_MODELS_DIR="${COVPLAN_SHARED_MODELS_DIR}")
target_link_libraries(covplan_obstacle_scenarios PRIVATE covplan_execution covplan_plan)

add_executable(covplan_selection_bench selection_bench.cc)
target_compile_options(covplan_selection_bench PRIVATE ${COVPLAN_WARNINGS})
covplan_headers(covplan_selection_bench PRIVATE bench/bench_buildings.h)
target_compile_definitions(covplan_selection_bench PRIVATE
  COVPLAN_SHARED_MODELS_DIR="${COVPLAN_SHARED_MODELS_DIR}")
target_link_libraries(covplan_selection_bench PRIVATE covplan_plan absl::strings)

add_executable(covplan_cull_bench cull_bench.cc)
target_compile_options(covplan_cull_bench PRIVATE ${COVPLAN_WARNINGS})
covplan_headers(covplan_cull_bench PRIVATE bench/bench_buildings.h)
target_compile_definitions(covplan_cull_bench PRIVATE
  COVPLAN_SHARED_MODELS_DIR="${COVPLAN_SHARED_MODELS_DIR}")
target_link_libraries(covplan_cull_bench PRIVATE covplan_plan)

# covplan plan end to end on buildings of 1 to 10 storeys, each run its own process.
add_executable(covplan_scale_bench scale_bench.cc)
target_compile_options(covplan_scale_bench PRIVATE ${COVPLAN_WARNINGS})
covplan_headers(covplan_scale_bench PRIVATE bench/bench_buildings.h)
target_compile_definitions(covplan_scale_bench PRIVATE
  COVPLAN_SHARED_MODELS_DIR="${COVPLAN_SHARED_MODELS_DIR}"
  COVPLAN_CLI_BIN="$<TARGET_FILE:covplan>")
target_link_libraries(covplan_scale_bench PRIVATE covplan_plan absl::strings)
add_dependencies(covplan_scale_bench covplan)

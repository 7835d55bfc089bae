# core: the planner library. No gRPC here; every stage is a function of data.
add_library(covplan_util STATIC
  util/canvas.cc
  util/child_process.cc
  util/context.cc
  util/file_io.cc
  util/huge_pages.cc
  util/image.cc
  util/pem_file.cc
  util/sha256.cc
  util/stages.cc
  util/utf8.cc
)
covplan_headers(covplan_util PUBLIC core/util)
target_compile_options(covplan_util PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_util PUBLIC absl::status absl::statusor absl::strings
  PRIVATE OpenSSL::Crypto PNG::PNG PkgConfig::CAIRO)

add_library(covplan_model STATIC
  model/building_generator.cc
  model/bim_semantics.cc
  model/bundle_store.cc
  model/sandboxed_conversion.cc
  model/internal/bundle_codec.cc
  model/internal/convex_cut.cc
  model/internal/detour_tile_check.cc
  model/internal/ply_header_check.cc
  model/internal/recast_tile.cc
  model/distance_field.cc
  model/distance_field_builder.cc
  model/internal/flood_fill.cc
  model/internal/triangle_box_overlap.cc
  model/frame_check.cc
  model/ifc_loader.cc
  model/mesh_loader.cc
  model/mesh_transform.cc
  model/mesh_validate.cc
  model/model_bundle.cc
  model/model_conversion.cc
  model/nav_layers.cc
  model/navmesh.cc
  model/navmesh_builder.cc
  model/occupancy_builder.cc
  model/profile_loader.cc
  model/ray_scene.cc
  model/storey_detector.cc
  model/storey_map.cc
  model/target_orientation.cc
  model/target_sampler.cc
  model/target_selection.cc
  model/triangle_mesh.cc
  model/voxel_filter.cc
)
covplan_headers(covplan_model PUBLIC core/model)
target_compile_options(covplan_model PRIVATE ${COVPLAN_WARNINGS})
target_compile_definitions(covplan_model PRIVATE COVPLAN_VERSION="${PROJECT_VERSION}")
target_link_libraries(covplan_model
  PUBLIC covplan_util covplan_proto Eigen3::Eigen absl::status absl::statusor
  PRIVATE assimp::assimp EXPAT::EXPAT octomap_lib embree recast_detour TBB::tbb absl::str_format absl::flat_hash_map
  PkgConfig::RE2)
# octomap headers appear in users of the bundle (occupancy checks), so expose them.
target_link_libraries(covplan_model PUBLIC octomap_lib)

# The viewpoint stage (paper §III-B to §III-D).
add_library(covplan_viewpoints STATIC
  viewpoints/candidate_generator.cc
  viewpoints/candidate_refinement.cc
  viewpoints/cover_instance.cc
  viewpoints/cover_iterated_search.cc
  viewpoints/cover_local_search.cc
  viewpoints/cover_max_coverage.cc
  viewpoints/cover_mip.cc
  viewpoints/fibonacci_sphere.cc
  viewpoints/self_occlusion_mask.cc
  viewpoints/sensor_model.cc
  viewpoints/set_cover.cc
  viewpoints/slab_cull.cc
  viewpoints/target_index.cc
  viewpoints/unreachable_parts.cc
  viewpoints/viewpoint_stage.cc
  viewpoints/visibility.cc
  viewpoints/visibility_sets.cc
)
covplan_headers(covplan_viewpoints PUBLIC core/viewpoints)
target_compile_options(covplan_viewpoints PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_viewpoints PUBLIC covplan_model PRIVATE TBB::tbb absl::str_format absl::flat_hash_map
  PkgConfig::CBC)

# Exports of plans (JSON, PLY, PNG maps, robot-stack files, plan.glb).
add_library(covplan_plan STATIC plan/coverage_report.cc plan/internal/unreachable_diagnosis.cc
  plan/internal/label_placement.cc plan/mission_time.cc plan/plan_builder.cc plan/plan_export.cc
  plan/geo_export.cc plan/plan_map.cc plan/plan_scene.cc plan/robot_exports.cc
  plan/plan_options.cc plan/sweep.cc)
covplan_headers(covplan_plan PUBLIC core/plan)
target_compile_options(covplan_plan PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_plan PUBLIC covplan_viewpoints covplan_route PRIVATE absl::str_format
  TinyGLTF::TinyGLTF PkgConfig::PROJ nlohmann_json::nlohmann_json)

# The route stage (paper §III-E).
add_library(covplan_route STATIC
  route/path_costs.cc
  route/route_builder.cc
  route/tsp.cc
)
covplan_headers(covplan_route PUBLIC core/route)
target_compile_options(covplan_route PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_route PUBLIC covplan_model PRIVATE TBB::tbb absl::str_format)

# Execution monitoring (paper §III-F).
add_library(covplan_execution STATIC
  execution/obstacle_map.cc
  execution/obstacle_navmesh.cc
  execution/obstacle_truth.cc
  execution/plan_visibility.cc
  execution/execution_session.cc
  execution/route_monitor.cc
)
covplan_headers(covplan_execution PUBLIC core/execution)
target_compile_options(covplan_execution PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_execution PUBLIC covplan_model covplan_viewpoints
  PRIVATE covplan_route recast_detour absl::str_format)

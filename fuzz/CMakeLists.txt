# libFuzzer targets (clang only; configure with -DCOVPLAN_BUILD_FUZZERS=ON, which also builds
# all our code with -fsanitize=fuzzer-no-link,address,undefined). fuzz/run.sh builds and runs
# them; docs/reliability.md has the numbers.
set(COVPLAN_FUZZ_FORMATS obj ply stl gltf glb dae fbx)
foreach(ext ${COVPLAN_FUZZ_FORMATS})
  add_executable(covplan_fuzz_mesh_${ext} mesh_loader_fuzzer.cc)
  target_compile_definitions(covplan_fuzz_mesh_${ext} PRIVATE COVPLAN_FUZZ_EXTENSION="${ext}")
  target_compile_options(covplan_fuzz_mesh_${ext} PRIVATE ${COVPLAN_WARNINGS})
  target_link_libraries(covplan_fuzz_mesh_${ext} PRIVATE covplan_model)
  target_link_options(covplan_fuzz_mesh_${ext} PRIVATE -fsanitize=fuzzer)
endforeach()

add_executable(covplan_fuzz_bundle_codec bundle_codec_fuzzer.cc)
target_compile_options(covplan_fuzz_bundle_codec PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_fuzz_bundle_codec PRIVATE covplan_model)
target_link_options(covplan_fuzz_bundle_codec PRIVATE -fsanitize=fuzzer)

add_executable(covplan_fuzz_write_seeds write_seeds.cc)
target_compile_options(covplan_fuzz_write_seeds PRIVATE ${COVPLAN_WARNINGS})
target_link_libraries(covplan_fuzz_write_seeds PRIVATE covplan_model assimp::assimp)

# libFuzzer targets, one a reader (COLLIDE_FUZZ=ON, clang only; scripts/fuzz builds and runs them).
# The libraries are instrumented by the flags scripts/fuzz configures (-fsanitize=fuzzer-no-link,...);
# each target adds libFuzzer's main.
set(COLLIDE_FUZZ_TARGETS fuzz_vcollide_meshes fuzz_vcollide_poses fuzz_binary_poses fuzz_obj fuzz_scene_json)
foreach(target IN LISTS COLLIDE_FUZZ_TARGETS)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE collide_common)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
# Beyond the readers: an accepted mesh through the phases.
add_executable(fuzz_mesh_pipeline fuzz_mesh_pipeline.cpp)
target_link_libraries(fuzz_mesh_pipeline PRIVATE collide_pipeline)
target_link_options(fuzz_mesh_pipeline PRIVATE -fsanitize=fuzzer)
add_custom_target(collide_fuzz DEPENDS ${COLLIDE_FUZZ_TARGETS} fuzz_mesh_pipeline)

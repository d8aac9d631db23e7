find_package(GTest REQUIRED)
include(GoogleTest)

# The V-Collide sample, in the repository (data/vcollide-nbody); COLLIDE_DATA overrides it at run time.
set(COLLIDE_TEST_DATA "${PROJECT_SOURCE_DIR}/data")

add_executable(collide_tests
  common/test_tri_tri.cpp
  common/test_io.cpp
  common/test_accuracy.cpp
  strategies/test_obb.cpp
  strategies/test_options.cpp
  strategies/test_auto_choice.cpp
  strategies/test_strategies.cpp
  strategies/test_peers.cpp
  strategies/test_family_strategies.cpp
  strategies/test_unmoved_boxes.cpp
  strategies/test_linked_list.cpp
  strategies/test_shapes.cpp
  strategies/test_capsules.cpp
  strategies/test_capsule_tree.cpp
  strategies/test_convex.cpp
  strategies/test_spheres.cpp
  strategies/test_threads.cpp
  pipeline/test_simulation.cpp
  pipeline/test_model.cpp
  pipeline/test_scene_families.cpp
  pipeline/test_static_pairs.cpp
  pipeline/test_distributed.cpp
  bench/test_bench.cpp
  bench/test_python_peers.cpp)
target_include_directories(collide_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(collide_tests PRIVATE collide_bench collide_distributed GTest::gtest_main)
target_compile_definitions(collide_tests PRIVATE
  COLLIDE_TEST_DATA="${COLLIDE_TEST_DATA}"
  COLLIDE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  COLLIDE_HAVE_CUDA=$<BOOL:${COLLIDE_HAVE_CUDA}>)
if(COLLIDE_HAVE_CUDA)
  # The GPU strategies, the device motion and the shared geometry compiled for the device; these
  # tests skip, saying why, when no GPU is present.
  target_sources(collide_tests PRIVATE gpu/test_gpu_broad.cpp gpu/test_gpu_narrow.cpp gpu/test_gpu_motion.cpp
                                       gpu/test_device_geometry.cu)
  target_link_libraries(collide_tests PRIVATE CUDA::cudart_static)
endif()
gtest_discover_tests(collide_tests DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES)

# The command line, end to end: exit codes and one-line errors on bad input.
add_test(NAME cli_end_to_end
  COMMAND ${CMAKE_COMMAND} -E env COLLIDE=$<TARGET_FILE:collide> COLLIDE_DATA=${COLLIDE_TEST_DATA}
          bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh)

# Packing the Python peers' libraries for a GPU host in parts, and joining them there (no network:
# a stand-in tree).
add_test(NAME gpu_peers_parts
  COMMAND ${CMAKE_COMMAND} -E env GPU_PEERS=${PROJECT_SOURCE_DIR}/scripts/gpu-peers
          bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gpu_peers_test.sh)

# The slab decomposition over MPI ranks (mpirun -np 1 to 4) against the single-process run;
# skipped (exit 77) where Open MPI was not found.
add_test(NAME mpi_decomposition
  COMMAND ${CMAKE_COMMAND} -E env COLLIDE=$<TARGET_FILE:collide>
          COLLIDE_MPI=$<$<BOOL:${COLLIDE_HAVE_MPI}>:$<TARGET_FILE:collide_mpi>> bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/mpi_test.sh)
set_tests_properties(mpi_decomposition PROPERTIES SKIP_RETURN_CODE 77)

# The quick benchmark suite once, and its JSON checked against the pipeline's own answer.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME bench_quick_json
  COMMAND ${CMAKE_COMMAND} -E env COLLIDE=$<TARGET_FILE:collide> COLLIDE_BUILD_TYPE=$<CONFIG>
          ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_quick_check.py)

# The report scripts, on a small fixed JSON file.
add_test(NAME scripts_pytest
  COMMAND ${Python3_EXECUTABLE} -m pytest -q ${PROJECT_SOURCE_DIR}/tools/report/tests
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

cmake_minimum_required(VERSION 3.25)
project(collide-lab VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Before any find_package: CGAL's package declares BUILD_TESTING off when nothing has declared it.
include(CTest)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CUDA_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# CUDA: AUTO enables it when nvcc is found; the CPU side builds and tests either way.
set(COLLIDE_CUDA AUTO CACHE STRING "Build the GPU side: AUTO, ON or OFF")
set_property(CACHE COLLIDE_CUDA PROPERTY STRINGS AUTO ON OFF)
set(COLLIDE_HAVE_CUDA OFF)
if(NOT COLLIDE_CUDA STREQUAL "OFF")
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90)  # Hopper, the cards the project is measured on
    endif()
    enable_language(CUDA)
    # CMake 3.25 predates nvcc 13 and does not know its C++20 flag.
    if(NOT CMAKE_CUDA20_STANDARD_COMPILE_OPTION)
      set(CMAKE_CUDA20_STANDARD_COMPILE_OPTION "-std=c++20")
      set(CMAKE_CUDA20_EXTENSION_COMPILE_OPTION "-std=c++20")
    endif()
    set(CMAKE_CUDA_STANDARD 20)
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
    set(COLLIDE_HAVE_CUDA ON)
  elseif(COLLIDE_CUDA STREQUAL "ON")
    message(FATAL_ERROR "COLLIDE_CUDA=ON but no CUDA compiler was found (put nvcc on PATH)")
  endif()
endif()
message(STATUS "collide-lab: CUDA ${COLLIDE_HAVE_CUDA}")

# One floating-point contraction policy on both sides: no fused multiply-add, so that the host and
# the device round every shared geometric predicate the same way and agree bit for bit.
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off> $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wall> $<$<COMPILE_LANGUAGE:CXX>:-Wextra>)
# Designated initializers leave members to their defaults on purpose (registry entries, option specs).
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wno-missing-field-initializers>)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(absl REQUIRED)
find_package(benchmark REQUIRED)
find_package(CGAL 5 REQUIRED)  # the exact oracle (header-only, with GMP and MPFR)
# The CPU strategies' frames on every core (--threads), the host's motion and the poses' staging;
# without it they run on one thread, with the same pairs.
find_package(OpenMP COMPONENTS CXX)
if(COLLIDE_HAVE_CUDA)
  find_package(CUDAToolkit REQUIRED)
endif()

# common/: geometry shared by host and device, scene types, file formats, the exact oracle, boxes.
add_library(collide_common STATIC
  common/src/pose.cpp
  common/src/bounds.cpp
  common/src/vcollide_io.cpp
  common/src/obj_io.cpp
  common/src/text_file.cpp
  common/src/scene_json.cpp
  common/src/exact.cpp
  common/src/convex.cpp
  common/src/precision_choice.cpp
  common/src/unmoved.cpp
  common/src/stage.cpp)
target_include_directories(collide_common PUBLIC common/include)
target_link_libraries(collide_common PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE tinyobjloader::tinyobjloader_double CGAL::CGAL)
if(OpenMP_CXX_FOUND)
  target_link_libraries(collide_common PRIVATE OpenMP::OpenMP_CXX)
endif()

# strategies/: the phase interfaces, the option schema and the registry; strategies/broad/<family>/ and
# strategies/narrow/<family>/ hold each algorithm family's CPU and GPU strategies side by side; gpu/ is the
# GPU runtime they share (buffers, launches, graphs, pair sinks, pose staging).
add_library(collide_strategies STATIC
  strategies/registry.cpp
  strategies/options.cpp
  strategies/auto_choice.cpp
  strategies/broad/box_broad_phase.cpp
  strategies/broad/brute_force/brute_force.cpp
  strategies/broad/sweep/linked_list.cpp
  strategies/broad/sweep/sort_sweep.cpp
  strategies/broad/cell_sweep/cell_sweep.cpp
  strategies/narrow/obb_tree/tree.cpp
  strategies/narrow/obb_tree/obb_tree.cpp
  strategies/narrow/spheres/spheres.cpp
  strategies/narrow/all_triangles/all_triangles.cpp)
if(COLLIDE_HAVE_CUDA)
  target_sources(collide_strategies PRIVATE
    gpu/device_pose.cpp
    strategies/broad/device_scene.cu
    strategies/broad/key_sort.cu
    strategies/broad/brute_force/gpu_brute.cu
    strategies/broad/sweep/sorted_sweep.cu
    strategies/broad/sweep/gpu_odd_even.cu
    strategies/broad/sweep/gpu_merge_port.cu
    strategies/broad/sweep/gpu_merge_path.cu
    strategies/broad/sweep/gpu_radix.cu
    strategies/broad/cell_sweep/gpu_cell_sweep.cu
    strategies/broad/lbvh/gpu_lbvh.cu
    strategies/narrow/gpu_narrow_phase.cu
    strategies/narrow/obb_tree/gpu_bfs.cu
    strategies/narrow/obb_tree/gpu_dfs.cu
    strategies/narrow/obb_tree/gpu_warp.cu
    strategies/narrow/all_triangles/gpu_all_triangles.cu)
  target_link_libraries(collide_strategies PUBLIC CUDA::cudart_static)
endif()
# The CPU strategies' threads (strategies/parallel.hpp) and the poses' staging (gpu/device_pose.cpp).
# Public: every C++ file that includes strategies/parallel.hpp compiles its templates alike (one
# definition). FindOpenMP gives its flags to C++ sources only: no .cu file is compiled with them.
if(OpenMP_CXX_FOUND)
  target_link_libraries(collide_strategies PUBLIC OpenMP::OpenMP_CXX)
endif()
# The peers, built where their Debian packages are: FCL, and Bullet's double-precision build.
find_package(fcl 0.7 CONFIG QUIET)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(BULLET_DOUBLE QUIET IMPORTED_TARGET bullet-float64)
endif()
set(COLLIDE_HAVE_FCL ${fcl_FOUND})
set(COLLIDE_HAVE_BULLET ${BULLET_DOUBLE_FOUND})
if(COLLIDE_HAVE_FCL)
  target_sources(collide_strategies PRIVATE strategies/peers/fcl.cpp)
  target_link_libraries(collide_strategies PRIVATE fcl)
endif()
if(COLLIDE_HAVE_BULLET)
  target_sources(collide_strategies PRIVATE strategies/peers/bullet.cpp)
  target_link_libraries(collide_strategies PRIVATE PkgConfig::BULLET_DOUBLE)
endif()
message(STATUS "collide-lab peers: FCL ${COLLIDE_HAVE_FCL}, Bullet ${COLLIDE_HAVE_BULLET}")
target_compile_definitions(collide_strategies PRIVATE COLLIDE_HAVE_CUDA=$<BOOL:${COLLIDE_HAVE_CUDA}>
  COLLIDE_HAVE_FCL=$<BOOL:${COLLIDE_HAVE_FCL}> COLLIDE_HAVE_BULLET=$<BOOL:${COLLIDE_HAVE_BULLET}>)
target_include_directories(collide_strategies PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(collide_strategies PUBLIC collide_common PRIVATE absl::flat_hash_map absl::flat_hash_set)

# pipeline/: the frame loop (replay and simulation with response), and the census of its narrow
# phase's work.
add_library(collide_pipeline STATIC
  pipeline/census.cpp
  pipeline/model.cpp
  pipeline/pipeline.cpp
  pipeline/simulation.cpp)
target_link_libraries(collide_pipeline PUBLIC collide_strategies)
if(COLLIDE_HAVE_CUDA)
  # The motion integrated on the device (simulate --motion device).
  target_sources(collide_pipeline PRIVATE pipeline/device_motion.cu)
  target_link_libraries(collide_pipeline PRIVATE CUDA::cudart_static)
endif()
target_compile_definitions(collide_pipeline PRIVATE COLLIDE_HAVE_CUDA=$<BOOL:${COLLIDE_HAVE_CUDA}>)
# The host's motion of large scenes on every core (pipeline/simulation.cpp), the static cache's sort.
if(OpenMP_CXX_FOUND)
  target_link_libraries(collide_pipeline PRIVATE OpenMP::OpenMP_CXX)
endif()

# generators/: meshes, scenes and the scene families.
add_library(collide_generators STATIC
  generators/meshes.cpp
  generators/scenes.cpp
  generators/families.cpp
  generators/extreme.cpp)
target_link_libraries(collide_generators PUBLIC collide_pipeline)

# bench/: the harness (Google Benchmark), its suites and the machine context of every result.
add_custom_target(collide_commit_header
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${CMAKE_BINARY_DIR}/generated/collide_commit.hpp
          -P ${PROJECT_SOURCE_DIR}/cmake/commit.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/collide_commit.hpp)
add_library(collide_bench STATIC bench/suites.cpp bench/harness.cpp bench/context.cpp bench/python_peers.cpp)
if(COLLIDE_HAVE_CUDA)
  # The yardstick of the broad phases: a bare CUB radix sort, timed in the same run.
  target_sources(collide_bench PRIVATE bench/references.cu)
endif()
add_dependencies(collide_bench collide_commit_header)
target_include_directories(collide_bench PRIVATE ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(collide_bench PUBLIC collide_generators PRIVATE benchmark::benchmark)
# The project's build type as built (Google Benchmark's library_build_type is its own library's).
# Where the Python peers are found beside a build (an installed one finds share/collide-lab/peers).
target_compile_definitions(collide_bench PRIVATE
  COLLIDE_BUILD_TYPE="$<CONFIG>" COLLIDE_HAVE_CUDA=$<BOOL:${COLLIDE_HAVE_CUDA}>
  COLLIDE_SOURCE_PEER_DIR="${PROJECT_SOURCE_DIR}/bench/peers")
if(COLLIDE_HAVE_CUDA)
  target_link_libraries(collide_bench PRIVATE CUDA::cudart_static)
endif()

# apps/: the programs.
add_executable(collide apps/collide/main.cpp apps/collide/demo.cpp apps/collide/generate.cpp)
target_link_libraries(collide PRIVATE collide_bench CLI11::CLI11)
# Where `collide demo` finds the V-Collide sample: COLLIDE_DATA, then share/collide-lab/data beside an
# installed program, then the source tree's data/.
target_compile_definitions(collide PRIVATE COLLIDE_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  COLLIDE_HAVE_CUDA=$<BOOL:${COLLIDE_HAVE_CUDA}>)

# distributed/: the slab decomposition (plain C++, tested without MPI) and `collide_mpi`, the
# detection over MPI ranks, built where Open MPI is (Debian's libopenmpi-dev).
add_library(collide_distributed STATIC distributed/slabs.cpp)
target_link_libraries(collide_distributed PUBLIC collide_common)
target_include_directories(collide_distributed PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(MPI COMPONENTS CXX QUIET)
set(COLLIDE_HAVE_MPI ${MPI_CXX_FOUND})
message(STATUS "collide-lab MPI: ${COLLIDE_HAVE_MPI}")
if(COLLIDE_HAVE_MPI)
  add_executable(collide_mpi apps/collide_mpi/main.cpp)
  target_link_libraries(collide_mpi PRIVATE collide_distributed collide_bench CLI11::CLI11 MPI::MPI_CXX)
  if(COLLIDE_HAVE_CUDA)
    target_link_libraries(collide_mpi PRIVATE CUDA::cudart_static)
  endif()
endif()

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

# The readers' fuzz targets (tests/fuzz/), off by default: libFuzzer comes with clang only.
option(COLLIDE_FUZZ "Build the libFuzzer targets of the input readers (clang)" OFF)
if(COLLIDE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(WARNING "COLLIDE_FUZZ: no fuzz targets: libFuzzer comes with clang, the compiler is ${CMAKE_CXX_COMPILER_ID}")
  else()
    include(CheckCXXSourceCompiles)
    set(CMAKE_REQUIRED_LINK_OPTIONS -fsanitize=fuzzer)
    check_cxx_source_compiles([[
      #include <cstddef>
      #include <cstdint>
      extern "C" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }]] COLLIDE_HAVE_LIBFUZZER)
    unset(CMAKE_REQUIRED_LINK_OPTIONS)
    if(COLLIDE_HAVE_LIBFUZZER)
      add_subdirectory(tests/fuzz)
    else()
      message(WARNING "COLLIDE_FUZZ: no fuzz targets: ${CMAKE_CXX_COMPILER} cannot link -fsanitize=fuzzer (libclang_rt.fuzzer)")
    endif()
  endif()
endif()

# Installation and packaging: `cmake --install build --prefix DIR` or `cpack --config build/CPackConfig.cmake`
# (cmake/packaging.cmake says what goes where).
include(cmake/packaging.cmake)

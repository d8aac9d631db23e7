# Installation and a relocatable package (included at the end of the top-level CMakeLists.txt).
#
#   cmake --install build --prefix DIR     DIR/bin: collide, collide_tests, collide_mpi (where built)
#                                          DIR/lib: the shared libraries they need beyond glibc,
#                                            libstdc++ and the NVIDIA driver (found through the
#                                            programs' RPATH $ORIGIN/../lib)
#                                          DIR/share/collide-lab: data/vcollide-nbody, tests/*.sh,
#                                            gpu-host, gpu-peers, peers/ (the Python peers),
#                                            build-info (commit, compilers, CUDA)
#   cpack --config build/CPackConfig.cmake build/collide-lab-<version>-Linux.tar.gz, the same tree
include_guard(GLOBAL)

set(COLLIDE_PROGRAMS collide)
foreach(program collide_tests collide_mpi)
  if(TARGET ${program})
    list(APPEND COLLIDE_PROGRAMS ${program})
  endif()
endforeach()

# DT_RPATH rather than DT_RUNPATH: an RPATH also serves the libraries' own dependencies (FCL's
# libccd, octomap), which a RUNPATH would leave to the system's search path.
set_target_properties(${COLLIDE_PROGRAMS} PROPERTIES INSTALL_RPATH "$ORIGIN/../lib")
set_property(TARGET ${COLLIDE_PROGRAMS} APPEND PROPERTY LINK_OPTIONS "LINKER:--disable-new-dtags")

install(TARGETS ${COLLIDE_PROGRAMS} RUNTIME_DEPENDENCY_SET collide_runtime_libraries
        RUNTIME DESTINATION bin)
# What a machine with only glibc (as new as the build machine's or newer), libstdc++ and the NVIDIA
# driver has: everything else travels. libcuda comes with the driver and must match it; the CUDA
# runtime is linked statically. Open MPI stays out: collide_mpi runs under the machine's own mpirun,
# whose libraries and plugins must be the ones it loads.
install(RUNTIME_DEPENDENCY_SET collide_runtime_libraries
        PRE_EXCLUDE_REGEXES
          "^linux-vdso" "^ld-linux" "^libc\\.so" "^libm\\.so" "^libstdc\\+\\+\\.so" "^libgcc_s\\.so"
          "^libpthread\\.so" "^libdl\\.so" "^librt\\.so" "^libutil\\.so" "^libresolv\\.so" "^libcuda\\.so"
          "^libnvidia-" "^libmpi" "^libopen-(pal|rte)\\.so"
        POST_EXCLUDE_REGEXES "/ld-linux[^/]*$" "/libc\\.so[^/]*$" "/libcuda\\.so[^/]*$"
        DESTINATION lib)

# A fixed layout (no multiarch lib/x86_64-linux-gnu): the RPATH, gpu-host and `collide demo` rely on it.
set(COLLIDE_SHARE_DIR share/collide-lab)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/vcollide-nbody DESTINATION ${COLLIDE_SHARE_DIR}/data)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/tests/cli/cli_test.sh ${PROJECT_SOURCE_DIR}/tests/cli/mpi_test.sh
        DESTINATION ${COLLIDE_SHARE_DIR}/tests)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/gpu-host ${PROJECT_SOURCE_DIR}/scripts/gpu-peers
        DESTINATION ${COLLIDE_SHARE_DIR})
# The Python peers (bench/peers), which `collide bench` runs from here; their wheels travel apart.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/bench/peers/ DESTINATION ${COLLIDE_SHARE_DIR}/peers
        FILES_MATCHING PATTERN "*.py" PATTERN "requirements.txt" PATTERN "__pycache__" EXCLUDE)

# build-info: what the package was built from, read by gpu-host for its records. The commit is the
# one the build's header names (written at every build), so it is read at install time.
set(COLLIDE_BUILD_INFO
  "version ${PROJECT_VERSION}\n"
  "build_type ${CMAKE_BUILD_TYPE}\n"
  "cxx_compiler ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}\n"
  "cuda ${COLLIDE_HAVE_CUDA}\n")
if(COLLIDE_HAVE_CUDA)
  list(APPEND COLLIDE_BUILD_INFO
    "cuda_compiler ${CMAKE_CUDA_COMPILER_ID} ${CMAKE_CUDA_COMPILER_VERSION}\n"
    "cuda_architectures ${CMAKE_CUDA_ARCHITECTURES}\n")
endif()
foreach(part FCL BULLET MPI)
  string(TOLOWER ${part} name)
  if(COLLIDE_HAVE_${part})
    list(APPEND COLLIDE_BUILD_INFO "${name} ON\n")
  else()
    list(APPEND COLLIDE_BUILD_INFO "${name} OFF\n")
  endif()
endforeach()
list(JOIN COLLIDE_BUILD_INFO "" COLLIDE_BUILD_INFO)
file(WRITE ${CMAKE_BINARY_DIR}/packaging/build-info.in "commit @COLLIDE_COMMIT@\n${COLLIDE_BUILD_INFO}")
install(CODE "
  set(COLLIDE_COMMIT unknown)
  file(STRINGS \"${CMAKE_BINARY_DIR}/generated/collide_commit.hpp\" line REGEX \"define COLLIDE_COMMIT\")
  if(line MATCHES \"\\\"([^\\\"]*)\\\"\")
    set(COLLIDE_COMMIT \"\${CMAKE_MATCH_1}\")
  endif()
  configure_file(\"${CMAKE_BINARY_DIR}/packaging/build-info.in\" \"${CMAKE_BINARY_DIR}/packaging/build-info\" @ONLY)
")
install(FILES ${CMAKE_BINARY_DIR}/packaging/build-info DESTINATION ${COLLIDE_SHARE_DIR})

set(CPACK_GENERATOR TGZ)
set(CPACK_PACKAGE_NAME collide-lab)
set(CPACK_PACKAGE_VENDOR collide-lab)
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "N-body collision detection benchmarks on CPU and GPU")
set(CPACK_PACKAGE_DIRECTORY ${CMAKE_BINARY_DIR})
set(CPACK_SOURCE_GENERATOR "")
include(CPack)

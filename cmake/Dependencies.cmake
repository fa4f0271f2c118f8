# Every dependency at its Debian 12 version. A missing one stops the configure with the name of
# the Debian package that provides it (scripts/setup.sh installs them all).

# bsac_require(<found-var> <what> <debian-package>)
function(bsac_require found what package)
  if(NOT ${found})
    message(FATAL_ERROR "${what} not found. Install it with: apt-get install ${package} "
                        "(or run scripts/setup.sh, which installs every dependency).")
  endif()
endfunction()

find_package(mujoco 2.2.2 QUIET)
bsac_require(mujoco_FOUND "MuJoCo 2.2.2" "libmujoco-dev libqhull-dev")
find_package(Eigen3 3.4 QUIET NO_MODULE)
bsac_require(Eigen3_FOUND "Eigen 3.4" "libeigen3-dev")
# OpenBLAS, pthread build, held to one thread (kernels/gemm.cc): our kernels call its GEMM
# from our own oneTBB shards. Not the serial build: Debian's serial libopenblas is built without
# locking and corrupts results when two threads call SGEMM at once (seen here: 5-82 wrong
# products in 40000 concurrent calls; the pthread build: none).
# Linked by full path, so the build's RUNPATH picks this library over whatever the system-wide
# libopenblas.so.0 alternative points to.
# (A binary that meets the serial build anyway, copied to another machine, refuses to start:
# kernels/isa.cc checks openblas_get_parallel().)
find_path(BSAC_OPENBLAS_PTHREAD_INCLUDE cblas.h
          PATHS /usr/include/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-pthread NO_DEFAULT_PATH)
find_library(BSAC_OPENBLAS_PTHREAD_LIBRARY openblas
             PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-pthread NO_DEFAULT_PATH)
if(BSAC_OPENBLAS_PTHREAD_INCLUDE AND BSAC_OPENBLAS_PTHREAD_LIBRARY)
  set(BSAC_OPENBLAS_FOUND TRUE)
  add_library(bsac_openblas INTERFACE)
  target_include_directories(bsac_openblas SYSTEM INTERFACE ${BSAC_OPENBLAS_PTHREAD_INCLUDE})
  target_link_libraries(bsac_openblas INTERFACE ${BSAC_OPENBLAS_PTHREAD_LIBRARY})
endif()
bsac_require(BSAC_OPENBLAS_FOUND "OpenBLAS (pthread build)" "libopenblas-pthread-dev")
# LIBXSMM (static, /usr/lib): JIT-generated kernels for the products of one update shard (batch
# 16-256), which it runs without OpenBLAS's packing (kernels/gemm.cc).
find_path(BSAC_XSMM_INCLUDE libxsmm.h)
find_library(BSAC_XSMM_LIBRARY NAMES libxsmm.a xsmm)
if(BSAC_XSMM_INCLUDE AND BSAC_XSMM_LIBRARY)
  set(BSAC_XSMM_FOUND TRUE)
  add_library(bsac_xsmm INTERFACE)
  target_include_directories(bsac_xsmm SYSTEM INTERFACE ${BSAC_XSMM_INCLUDE})
  target_link_libraries(bsac_xsmm INTERFACE ${BSAC_XSMM_LIBRARY} ${CMAKE_DL_LIBS} Threads::Threads)
endif()
bsac_require(BSAC_XSMM_FOUND "LIBXSMM" "libxsmm-dev")
# kernels/gemm.cc relies on 1.17's kernel interface (libxsmm_smmdispatch with these flags).
file(STRINGS ${BSAC_XSMM_INCLUDE}/libxsmm_version.h BSAC_XSMM_VERSION_LINES
     REGEX "#define LIBXSMM_CONFIG_VERSION_(MAJOR|MINOR) ")
string(REGEX REPLACE ".*MAJOR +([0-9]+).*" "\\1" BSAC_XSMM_MAJOR "${BSAC_XSMM_VERSION_LINES}")
string(REGEX REPLACE ".*MINOR +([0-9]+).*" "\\1" BSAC_XSMM_MINOR "${BSAC_XSMM_VERSION_LINES}")
if(NOT "${BSAC_XSMM_MAJOR}.${BSAC_XSMM_MINOR}" STREQUAL "1.17")
  message(FATAL_ERROR "LIBXSMM ${BSAC_XSMM_MAJOR}.${BSAC_XSMM_MINOR} found; the kernels are "
                      "written for 1.17 (Debian 12's libxsmm-dev).")
endif()
find_package(TBB 2021 QUIET)
bsac_require(TBB_FOUND "oneTBB 2021" "libtbb-dev")
find_package(HDF5 1.10 QUIET COMPONENTS C)
bsac_require(HDF5_FOUND "HDF5 1.10 (C API)" "libhdf5-dev")
find_package(fmt 9 QUIET)
bsac_require(fmt_FOUND "fmt" "libfmt-dev")
find_package(CLI11 2 QUIET CONFIG)
bsac_require(CLI11_FOUND "CLI11" "libcli11-dev")
find_package(nlohmann_json 3 QUIET CONFIG)
bsac_require(nlohmann_json_FOUND "nlohmann-json" "nlohmann-json3-dev")
find_package(tomlplusplus 3 QUIET)
bsac_require(tomlplusplus_FOUND "toml++" "libtomlplusplus-dev")
find_package(Threads REQUIRED)
if(BSAC_BUILD_TESTS)
  find_package(GTest QUIET)
  bsac_require(GTest_FOUND "GoogleTest" "libgtest-dev")
endif()
if(BSAC_BUILD_BENCH)
  find_package(benchmark QUIET)
  bsac_require(benchmark_FOUND "Google Benchmark" "libbenchmark-dev")
endif()

# Open MPI for `bsac sweep` under mpirun (engine/sweep.cc); on when found, the plain build needs
# none of it.
find_package(MPI QUIET COMPONENTS CXX)
option(BSAC_MPI "bsac sweep shares a grid over MPI ranks (libopenmpi-dev)" ${MPI_CXX_FOUND})
if(BSAC_MPI)
  bsac_require(MPI_CXX_FOUND "MPI (C++ bindings of the C API)" "libopenmpi-dev openmpi-bin")
endif()

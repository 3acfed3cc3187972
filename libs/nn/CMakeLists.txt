# Dense networks, backprop and Adam. SOFTARM_BLAS picks the GEMM behind nn::Gemm():
# OpenBLAS measured 2-3x faster than Eigen's own kernels on one core (see
# docs/benchmarks_ddpg.md); eigen keeps the build free of a BLAS.
set(SOFTARM_BLAS "openblas" CACHE STRING "GEMM backend of libs/nn: openblas or eigen")
set_property(CACHE SOFTARM_BLAS PROPERTY STRINGS openblas eigen)

softarm_library(NAME nn
  SOURCES gemm.cc mlp.cc adam.cc losses.cc network_io.cc
  DEPS Eigen3::Eigen softarm::proto)
# errno from sqrt is never read here, and keeping it would stop GCC from vectorising the
# Adam loop (measured: Adam was 7.7% of a paper update with scalar vsqrtss/vdivss).
target_compile_options(softarm_nn PRIVATE -fno-math-errno)

if(SOFTARM_BLAS STREQUAL "openblas")
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(SOFTARM_OPENBLAS REQUIRED IMPORTED_TARGET openblas)
  target_link_libraries(softarm_nn PRIVATE PkgConfig::SOFTARM_OPENBLAS)
  target_compile_definitions(softarm_nn PRIVATE SOFTARM_NN_USE_OPENBLAS)
elseif(NOT SOFTARM_BLAS STREQUAL "eigen")
  message(FATAL_ERROR "SOFTARM_BLAS must be openblas or eigen, not '${SOFTARM_BLAS}'")
endif()

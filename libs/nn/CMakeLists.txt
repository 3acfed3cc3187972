# Dense networks, backprop and Adam. The update's GEMMs run on the kernel measured
# fastest per shape (nn::GemmKernel::kAuto with tuning: the packed AVX-512 or AVX2 kernels
# of packed_gemm.cc, one_row_gemm.cc, or the reference backend);
# SOFTARM_BLAS picks the reference backend behind it (small shapes, CPUs without AVX2,
# `bench update --gemm reference`). Measured (docs/benchmarks.md): Eigen matches
# OpenBLAS 0.3.21 at the paper's 400-wide layers and was 3x faster at 256-wide ones on
# the Zen 1 machine, hence eigen by default; openblas stays selectable.
set(SOFTARM_BLAS "eigen" CACHE STRING "GEMM backend of libs/nn: openblas or eigen")
set_property(CACHE SOFTARM_BLAS PROPERTY STRINGS openblas eigen)

softarm_library(NAME nn
  SOURCES cpu_features.cc gemm.cc kernel_selector.cc split_pool.cc packed_gemm.cc one_row_gemm.cc packed_gemm_bf16.cc mlp.cc adam.cc losses.cc
  DEPS Eigen3::Eigen)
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
# `softarm bench peak` (register-only FMA kernels): measurement code, kept out of the
# production library like softarm::rl_bench.
softarm_library(NAME nn_bench SOURCES fma_peak.cc DEPS softarm::nn)
# nn::Mlp <-> proto::Network (checkpoints, weights, policy files), kept out of the
# network code so that it links no protobuf; validates through libs/wire.
softarm_library(NAME nn_codec SOURCES network_codec.cc
                DEPS softarm::nn softarm::wire softarm::proto)

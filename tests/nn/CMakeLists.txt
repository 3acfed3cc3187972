softarm_test(NAME nn_test
  SOURCES mlp_test.cc adam_test.cc gemm_test.cc packed_gemm_test.cc split_gemm_test.cc
          kernel_selector_test.cc gemm_plan_test.cc network_codec_test.cc
  DEPS softarm::nn softarm::nn_codec)
softarm_test(NAME nn_bench_test SOURCES fma_peak_test.cc DEPS softarm::nn_bench)
# sgemm of the project's kernels against the GEMM libraries Debian ships (OpenBLAS, BLIS,
# oneDNN) on the learner's shapes: a benchmark, not a ctest test (docs/benchmarks.md).
if(SOFTARM_BUILD_BENCHMARKS)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(SOFTARM_PEER_OPENBLAS IMPORTED_TARGET openblas)
  find_library(SOFTARM_DNNL_LIBRARY dnnl)
  find_path(SOFTARM_DNNL_INCLUDE dnnl.h)
  if(SOFTARM_PEER_OPENBLAS_FOUND AND SOFTARM_DNNL_LIBRARY AND SOFTARM_DNNL_INCLUDE)
    add_executable(nn_gemm_peers_bench gemm_peers_bench.cc gemm_peers.cc)
    target_include_directories(nn_gemm_peers_bench PRIVATE ${SOFTARM_DNNL_INCLUDE})
    target_link_libraries(nn_gemm_peers_bench PRIVATE softarm::nn benchmark::benchmark
                          PkgConfig::SOFTARM_PEER_OPENBLAS ${SOFTARM_DNNL_LIBRARY} ${CMAKE_DL_LIBS})
    softarm_target_settings(nn_gemm_peers_bench)
  else()
    message(STATUS "nn_gemm_peers_bench skipped: needs libopenblas-dev and libdnnl-dev")
  endif()
endif()

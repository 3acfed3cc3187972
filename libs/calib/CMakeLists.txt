# Floor 2: fitting the arm model to a physical arm's measurements (softarm calibrate).
softarm_library(NAME calib
  SOURCES calibration.cc
  DEPS softarm::arm softarm::config)
# GCC 12 reports false positives (-Wmaybe-uninitialized, -Warray-bounds) inside Eigen's
# AVX-512 GEMM packing kernels under -march=native, which the 15x15 solves and the
# eigen-decomposition here instantiate; the warnings point into avx512fintrin.h, not here.
set_source_files_properties(calibration.cc PROPERTIES
  COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-array-bounds")

# Floor 2: fitting the arm model (and its actuation) to a physical arm's measurements
# (softarm calibrate).
softarm_library(NAME calib
  SOURCES calibration.cc csv_fields.cc excitation.cc identification.cc
  DEPS softarm::arm softarm::actuation softarm::config)
# GCC 12 reports false positives (-Wmaybe-uninitialized, -Warray-bounds) inside Eigen's
# AVX-512 GEMM packing kernels under -march=native, which the 15x15 (and 45x45) solves and
# the eigen-decompositions here instantiate; the warnings point into avx512fintrin.h, not here.
set_source_files_properties(calibration.cc identification.cc PROPERTIES
  COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-array-bounds")

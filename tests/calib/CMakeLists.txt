softarm_test(NAME calibration_test SOURCES calibration_test.cc DEPS softarm::calib softarm::eval)
softarm_test(NAME calibrate_cli_test SOURCES calibrate_cli_test.cc)
target_include_directories(calibrate_cli_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(calibrate_cli_test PRIVATE SOFTARM_BIN="$<TARGET_FILE:softarm>")
add_dependencies(calibrate_cli_test softarm)
# The same GCC 12 false positives in Eigen's AVX-512 kernels as libs/calib (see there).
set_source_files_properties(calibration_test.cc PROPERTIES
  COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-array-bounds")
softarm_test(NAME identification_test SOURCES identification_test.cc DEPS softarm::calib)
set_source_files_properties(identification_test.cc PROPERTIES
  COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-array-bounds")

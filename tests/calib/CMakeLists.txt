softarm_test(NAME calibration_test SOURCES calibration_test.cc DEPS softarm::calib softarm::eval)
softarm_test(NAME calibrate_cli_test SOURCES calibrate_cli_test.cc)
target_compile_definitions(calibrate_cli_test PRIVATE SOFTARM_BIN="$<TARGET_FILE:softarm>")
add_dependencies(calibrate_cli_test softarm)

softarm_test(NAME calibration_test SOURCES calibration_test.cc DEPS softarm::calib softarm::eval)

softarm_test(NAME util_test SOURCES util_test.cc frame_test.cc result_test.cc DEPS softarm::util)

softarm_test(NAME actuation_test SOURCES actuator_test.cc DEPS softarm::actuation)

softarm_test(NAME arm_test SOURCES pcc_model_test.cc ik_test.cc DEPS softarm::arm)

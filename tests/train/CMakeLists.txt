# Tests of services/train.
softarm_test(NAME progress_line_test SOURCES progress_line_test.cc DEPS softarm::train_app)

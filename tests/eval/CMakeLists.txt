softarm_test(NAME eval_test SOURCES evaluation_test.cc reports_codec_test.cc DEPS softarm::eval)

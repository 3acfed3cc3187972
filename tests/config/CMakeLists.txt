softarm_test(NAME config_test SOURCES keys_test.cc DEPS softarm::config)
softarm_test(NAME run_config_test SOURCES run_config_test.cc check_messages_test.cc DEPS softarm::service_common)

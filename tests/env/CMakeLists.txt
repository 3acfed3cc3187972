softarm_test(NAME env_test SOURCES reach_env_test.cc tasks_test.cc observation_test.cc
                                    actuated_env_test.cc
             DEPS softarm::env)

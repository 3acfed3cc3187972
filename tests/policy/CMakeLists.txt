softarm_test(NAME policy_test SOURCES policy_file_test.cc
             DEPS softarm::policy softarm::nn_codec TIMEOUT 30 LABELS policy)

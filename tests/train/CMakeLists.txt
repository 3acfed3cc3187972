# Tests of services/train: the stop policy and the summary (pure), the progress line, and
# the train app in process with shell scripts standing in for its children.
softarm_test(NAME progress_line_test SOURCES progress_line_test.cc watch_table_test.cc
             DEPS softarm::train_app)
softarm_test(NAME train_test SOURCES stop_policy_test.cc train_summary_test.cc train_app_test.cc
             DEPS softarm::train_app softarm::wire_testing TIMEOUT 60 LABELS services)

# `softarm train` as an app (train_app.h): supervising the run's processes, following the
# run from outside, the progress line, the stop policy and the summary. The CLI gives it a
# DDS participant; tests/train runs it in process.
# Following a run from outside: train's monitor, and `softarm watch`'s.
softarm_library(NAME train_monitor SOURCES run_monitor.cc
                DEPS softarm::report softarm::eval softarm::transport softarm::service_common)
softarm_library(NAME train_app
  SOURCES progress_line.cc supervisor.cc stop_policy.cc train_summary.cc train_app.cc
          watch_table.cc
  DEPS softarm::train_monitor softarm::agent softarm::plot softarm::report softarm::policy
       softarm::eval softarm::util softarm::service_common)

# Floor 4 (no DDS): the acting and learning loops that the worker, learner and the
# single-process trainer share, so the distributed system runs the reference's code.
softarm_library(NAME agent
  SOURCES rate_limiter.cc rollout.cc trainer_settings.cc trainer.cc credit_window.cc batch_ledger.cc
  DEPS softarm::rl softarm::env softarm::eval softarm::nn softarm::proto
  PRIVATE_DEPS softarm::policy softarm::util)

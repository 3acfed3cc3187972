softarm_test(NAME agent_test SOURCES rate_limiter_test.cc rollout_test.cc trainer_test.cc
                                    credit_window_test.cc batch_ledger_test.cc
             DEPS softarm::agent)
softarm_test(NAME learning_test SOURCES learning_test.cc DEPS softarm::agent TIMEOUT 900
             LABELS learning)
if(SOFTARM_BUILD_BENCHMARKS)
  add_executable(agent_rollout_bench rollout_bench.cc)
  target_link_libraries(agent_rollout_bench PRIVATE softarm::agent benchmark::benchmark)
  softarm_target_settings(agent_rollout_bench)
endif()

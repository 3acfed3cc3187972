softarm_test(NAME rl_test
  SOURCES replay_buffer_test.cc ou_noise_test.cc nstep_adder_test.cc learner_test.cc
          checkpoint_test.cc algorithm_test.cc gemm_plan_file_test.cc transitions_codec_test.cc
  DEPS softarm::rl softarm::wire_testing)
softarm_test(NAME rl_bench_test SOURCES update_benchmark_test.cc DEPS softarm::rl_bench)
# Its own binary: it interposes malloc for the whole process.
softarm_test(NAME rl_no_allocation_test
  SOURCES no_allocation_test.cc
  DEPS softarm::rl)
if(SOFTARM_BUILD_BENCHMARKS)
  add_executable(rl_update_bench update_bench.cc)
  target_link_libraries(rl_update_bench PRIVATE softarm::rl benchmark::benchmark)
  softarm_target_settings(rl_update_bench)
endif()
softarm_test(NAME rl_checkpoint_rotation_test SOURCES checkpoint_rotation_test.cc
             DEPS softarm::rl TIMEOUT 30)

# An algorithm is one folder here (its sources below) plus one line in
# algorithm_registry.cc.
softarm_library(NAME rl
  SOURCES rng.cc sum_tree.cc transition.cc replay_buffer.cc ou_noise.cc nstep_adder.cc
          learner_settings.cc algorithm_registry.cc learner.cc checkpoint.cc
          checkpoint_rotation.cc gemm_plan_file.cc transitions_codec.cc
          ddpg/deterministic_actor_critic.cc ddpg/ddpg.cc
          td3/td3.cc
  DEPS softarm::nn softarm::proto softarm::util softarm::config softarm::wire Eigen3::Eigen
  PRIVATE_DEPS softarm::nn_codec softarm::version spdlog::spdlog)
# `softarm bench update` and its test: measurement code, kept out of the learner's
# production library.
softarm_library(NAME rl_bench SOURCES update_benchmark.cc DEPS softarm::rl softarm::nn
                softarm::nn_bench)

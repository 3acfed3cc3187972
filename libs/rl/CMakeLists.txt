find_package(ZLIB REQUIRED)
softarm_library(NAME rl
  SOURCES rng.cc sum_tree.cc replay_buffer.cc ou_noise.cc nstep_adder.cc
          learner_settings.cc learner.cc checkpoint.cc checkpoint_rotation.cc update_benchmark.cc
  DEPS softarm::nn softarm::proto softarm::util softarm::config Eigen3::Eigen
  PRIVATE_DEPS spdlog::spdlog ZLIB::ZLIB)

find_package(ZLIB REQUIRED)
softarm_library(NAME rl
  SOURCES rng.cc sum_tree.cc replay_buffer.cc ou_noise.cc nstep_adder.cc
          learner_settings.cc learner.cc checkpoint.cc update_benchmark.cc
  DEPS softarm::nn softarm::proto softarm::util softarm::wire Eigen3::Eigen
  PRIVATE_DEPS softarm::wire_network spdlog::spdlog ZLIB::ZLIB)

softarm_test(NAME nn_test
  SOURCES mlp_test.cc adam_test.cc gemm_test.cc
  DEPS softarm::nn)

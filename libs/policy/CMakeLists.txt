# Floor 3: policy files (a trained actor with the environment that gives its inputs
# meaning), framed like checkpoints (libs/util/frame.h), and the controller that acts
# with one.
softarm_library(NAME policy
  SOURCES policy_file.cc policy_controller.cc
  DEPS softarm::env softarm::nn softarm::util softarm::wire softarm::proto
  PRIVATE_DEPS softarm::nn_codec)

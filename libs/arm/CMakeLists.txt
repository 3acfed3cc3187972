# Floor 1: PCC kinematics of the soft arm. Knows nothing of learning or DDS.
softarm_library(NAME arm
  SOURCES arm_params.cc pcc_model.cc ik.cc
  DEPS Eigen3::Eigen softarm::config)

# Floor 2: the paper's MDP and the task suite, batched. Knows nothing of networks or DDS.
softarm_library(NAME env
  SOURCES env_settings.cc observation.cc reach_env.cc tasks.cc
  DEPS softarm::actuation softarm::arm softarm::config)

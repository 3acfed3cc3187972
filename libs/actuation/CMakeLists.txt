# Floor 1: from chamber command to chamber length (dead time, lag, hysteresis, static map).
# Knows nothing of the arm's geometry, learning or DDS.
softarm_library(NAME actuation
  SOURCES actuation_params.cc actuator.cc
  DEPS softarm::config)

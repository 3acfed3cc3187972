# Floor 3: the arm in the loop without DDS: the driver protocol, the drivers (a child
# process, the built-in simulated arm), the safety envelope and the rig's per-step logic.
softarm_library(NAME rig
  SOURCES rig_settings.cc driver_protocol.cc process_driver.cc sim_driver.cc safety.cc
          rig_loop.cc
  DEPS softarm::actuation softarm::arm softarm::config softarm::wire softarm::util)

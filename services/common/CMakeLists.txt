# Shared by the services: configuration, signals, metrics, command-line handling.
softarm_library(NAME service_common
  SOURCES run_config.cc service_runtime.cc
  DEPS softarm::agent softarm::wire_codecs softarm::transport softarm::proto softarm::util spdlog::spdlog)

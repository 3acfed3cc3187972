# Shared by the services and the CLI: configuration, the command-line convention,
# signals, metrics, logging.
softarm_library(NAME service_common
  SOURCES run_config.cc command_line.cc service_runtime.cc json_log_formatter.cc
          process_identity.cc run_lock.cc incarnation.cc rig_client.cc
  DEPS softarm::agent softarm::policy softarm::nn_codec softarm::transport softarm::security softarm::rig
       softarm::proto softarm::util softarm::config softarm::version spdlog::spdlog CLI11::CLI11
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

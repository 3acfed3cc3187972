# libs/transport: typed protobuf pub/sub over DDS with a Fast DDS and a Cyclone DDS
# backend (see transport.h and docs/transport.md).
add_subdirectory(cyclonedds)

# The vendor tuning files of deploy/dds/ are compiled in, so the shipped files are what
# the library applies; editing one re-runs configure.
set(_dds_dir ${PROJECT_SOURCE_DIR}/deploy/dds)
file(READ ${_dds_dir}/cyclonedds.xml SOFTARM_CYCLONE_XML)
file(READ ${_dds_dir}/fastdds.xml SOFTARM_FASTDDS_XML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${_dds_dir}/cyclonedds.xml ${_dds_dir}/fastdds.xml)
configure_file(embedded_config.cc.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_config.cc @ONLY)

softarm_library(NAME transport
  SOURCES
    qos.cc
    transport.cc
    validation.cc
    pubsub.cc
    sample_messages.cc
    benchmark.cc
    ${CMAKE_CURRENT_BINARY_DIR}/embedded_config.cc
    fastdds/envelope_type.cc
    fastdds/fastdds_participant.cc
    cyclonedds/cyclone_participant.cc
    inprocess/inprocess_participant.cc
  DEPS softarm::proto softarm::config Threads::Threads
  PRIVATE_DEPS softarm::util fastrtps fastcdr softarm_transport_cyclone_wire spdlog::spdlog)

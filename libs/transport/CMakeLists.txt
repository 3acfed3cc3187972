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

# Bytes, topics and QoS: what a message must contain is libs/wire's (softarm::wire, which
# needs only proto); the subscriber runs its validators once per received sample.
softarm_library(NAME transport
  SOURCES
    qos.cc
    transport.cc
    message_topic.cc
    reject_stats.cc
    pubsub.cc
    ${CMAKE_CURRENT_BINARY_DIR}/embedded_config.cc
    fastdds/envelope_type.cc
    fastdds/fastdds_participant.cc
    cyclonedds/cyclone_participant.cc
    inprocess/inprocess_participant.cc
  DEPS softarm::proto softarm::wire softarm::config Threads::Threads
  PRIVATE_DEPS softarm::util fastrtps fastcdr softarm_transport_cyclone_wire spdlog::spdlog)

# The two-process loopback benchmark (fork()s, see benchmark.h): linked only by the tests
# and the `softarm bench transport` command, never by the services.
softarm_library(NAME transport_testing
  SOURCES benchmark.cc
  DEPS softarm::transport
  PRIVATE_DEPS softarm::wire_testing)

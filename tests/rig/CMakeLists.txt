# The arm in the loop: driver protocol, drivers, envelope, the rig's loop (fast unit
# tests), the rig app over the in-process transport, and softarm-rig as a process over
# DDS on loopback (a few seconds).
softarm_test(NAME rig_dds_test SOURCES rig_dds_test.cc
             DEPS softarm::rig softarm::transport softarm::security
             TIMEOUT 120 LABELS rig)
# A stand-in streaming client that the SIGKILL test kills.
add_executable(rig_stream_client rig_stream_client.cc)
target_link_libraries(rig_stream_client PRIVATE softarm::rig softarm::transport)
softarm_target_settings(rig_stream_client)
target_compile_definitions(rig_dds_test PRIVATE SOFTARM_RIG_BIN="$<TARGET_FILE:softarm-rig>"
                           SOFTARM_STREAM_CLIENT_BIN="$<TARGET_FILE:rig_stream_client>")
add_dependencies(rig_dds_test softarm-rig rig_stream_client)
softarm_test(NAME rig_test
             SOURCES driver_protocol_test.cc safety_test.cc rig_loop_test.cc
                     process_driver_test.cc sim_driver_test.cc
             DEPS softarm::rig softarm::env softarm::calib
             TIMEOUT 60 LABELS rig)
softarm_test(NAME rig_app_test SOURCES rig_app_test.cc
             DEPS softarm::rig_app softarm::wire_testing
             TIMEOUT 120 LABELS rig)

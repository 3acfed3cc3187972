# Tests of libs/transport. Every DDS test uses loopback-only settings with per-test run
# ids and domains (test_support.h), so ctest may run them in parallel.
add_executable(transport_peer transport_peer.cc)
target_link_libraries(transport_peer PRIVATE softarm::transport softarm::transport_testing
                      softarm::wire_testing softarm::util CLI11::CLI11)
softarm_target_settings(transport_peer)

softarm_test(NAME transport_reject_stats_test SOURCES reject_stats_test.cc
             DEPS softarm::transport TIMEOUT 30 LABELS transport)
# Its own binary: it reads the rate-limited reject log, which is process-wide.
softarm_test(NAME transport_boundary_test SOURCES boundary_test.cc
             DEPS softarm::transport softarm::wire_testing spdlog::spdlog TIMEOUT 30
             LABELS transport)
softarm_test(NAME transport_test SOURCES transport_test.cc
             DEPS softarm::transport softarm::wire_testing TIMEOUT 60 LABELS transport)
target_compile_definitions(transport_test PRIVATE SOFTARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
softarm_test(NAME transport_fastdds_qos_test SOURCES fastdds_qos_test.cc
             DEPS softarm::transport TIMEOUT 30 LABELS transport)
target_compile_definitions(transport_fastdds_qos_test PRIVATE
                           SOFTARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
softarm_test(NAME transport_interop_test SOURCES interop_test.cc
             DEPS softarm::transport TIMEOUT 60 LABELS transport)
target_compile_definitions(transport_interop_test PRIVATE
                           TRANSPORT_PEER_PATH="$<TARGET_FILE:transport_peer>")
add_dependencies(transport_interop_test transport_peer)
softarm_test(NAME transport_benchmark_test SOURCES benchmark_test.cc
             DEPS softarm::transport_testing TIMEOUT 60 LABELS transport)

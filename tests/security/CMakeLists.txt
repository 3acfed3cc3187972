# Tests of libs/security and of the backends' DDS Security wiring (label security).
softarm_test(NAME security_pki_test SOURCES pki_test.cc
             DEPS softarm::security OpenSSL::Crypto TIMEOUT 60 LABELS security)
softarm_test(NAME security_settings_test SOURCES security_settings_test.cc
             DEPS softarm::security TIMEOUT 60 LABELS security)
add_executable(secure_peer secure_peer.cc)
target_link_libraries(secure_peer PRIVATE softarm::security softarm::transport
                      softarm::wire_testing CLI11::CLI11)
softarm_target_settings(secure_peer)
softarm_test(NAME secure_transport_test SOURCES secure_transport_test.cc
             DEPS softarm::security softarm::transport TIMEOUT 120 LABELS security)
target_compile_definitions(secure_transport_test PRIVATE
                           SECURE_PEER_PATH="$<TARGET_FILE:secure_peer>")
add_dependencies(secure_transport_test secure_peer)

# A secure softarm train per vendor, with outsiders and bad input (secure_e2e.sh).
set(SECURE_E2E_DEPS softarm softarm-learner softarm-worker softarm-evaluator)
function(softarm_secure_e2e name)
  add_test(NAME security.e2e_${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/secure_e2e.sh ${PROJECT_BINARY_DIR}/bin ${name}
                   ${ARGN})
  set_tests_properties(security.e2e_${name} PROPERTIES RUN_SERIAL TRUE TIMEOUT 400
                       LABELS "security;e2e")
endfunction()
softarm_secure_e2e(cyclonedds --transport.dds cyclonedds)
softarm_secure_e2e(fastdds --transport.dds fastdds)

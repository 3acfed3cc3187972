# Several hosts for real (issue #14): network namespaces on a bridge, the services as
# built on each, faults made with nftables. Needs root, ip and nft: otherwise each test
# exits 77 with the reason and ctest reports it as skipped (SKIP_RETURN_CODE), never as
# passed. They run serially (each wants both cores); label `net`, under 5 minutes in all
# on the 2-core machine. The flags (the e2e task box, tests/CMakeLists.txt) go into the
# run's shared configuration file.
set(NET_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(BIN_DIR ${PROJECT_BINARY_DIR}/bin)

function(softarm_net_test name timeout)
  add_test(NAME net.${name} COMMAND ${ARGN})
  set_tests_properties(net.${name} PROPERTIES RUN_SERIAL TRUE TIMEOUT ${timeout} LABELS net
                       SKIP_RETURN_CODE 77)
endfunction()

# A credit timeout longer than the partition: the cut-off worker must go on after the heal
# because its writer matched the learner's reader again (CreditWindow's write-off), not
# because the timeout happened to fall soon after the heal (0-10 s with the default).
softarm_net_test(faults_multicast_mixed 720 ${NET_DIR}/net_e2e.sh ${BIN_DIR} faults ${E2E_TASK_BOX}
                 --worker.credit_timeout_s 60)
softarm_net_test(unicast_evaluator_host 300 ${NET_DIR}/net_e2e.sh ${BIN_DIR} unicast ${E2E_TASK_BOX})
softarm_net_test(discovery_server_fastdds 200 ${NET_DIR}/net_e2e.sh ${BIN_DIR} discovery_server
                 ${E2E_TASK_BOX})
softarm_net_test(shared_runs_folder 120 ${NET_DIR}/shared_root_e2e.sh ${BIN_DIR})

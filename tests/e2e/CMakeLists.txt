# End-to-end and fault tests of the whole system: real processes over loopback DDS. They
# run serially (each needs both cores) and are bounded by env steps and a learning
# target, with generous wall-clock limits only to catch hangs.
set(E2E_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(BIN_DIR ${PROJECT_BINARY_DIR}/bin)
set(E2E_DEPS softarm softarm-learner softarm-worker softarm-evaluator)

# E2E_TASK_BOX (tests/CMakeLists.txt): the learning task of every system test.
# name, then softarm train flags.
function(softarm_e2e_train name)
  add_test(NAME e2e.train_${name}
           COMMAND ${E2E_DIR}/train_e2e.sh ${BIN_DIR} ${name} 150000 0.5 ${E2E_TASK_BOX} ${ARGN})
  set_tests_properties(e2e.train_${name} PROPERTIES RUN_SERIAL TRUE TIMEOUT 1000 LABELS e2e
                       ENVIRONMENT "E2E_TIMEOUT_S=900")
endfunction()
softarm_e2e_train(cyclonedds --transport.dds cyclonedds)
softarm_e2e_train(fastdds --transport.dds fastdds)
softarm_e2e_train(mixed --transport.dds fastdds --train.worker_dds cyclonedds)

add_test(NAME e2e.fault_tolerance COMMAND ${E2E_DIR}/fault_e2e.sh ${BIN_DIR})
set_tests_properties(e2e.fault_tolerance PROPERTIES RUN_SERIAL TRUE TIMEOUT 900 LABELS e2e)

add_test(NAME e2e.orphaned_children_stop COMMAND ${E2E_DIR}/orphan_e2e.sh ${BIN_DIR})
set_tests_properties(e2e.orphaned_children_stop PROPERTIES RUN_SERIAL TRUE TIMEOUT 120
                     LABELS e2e)

add_test(NAME e2e.prometheus_scrape COMMAND ${E2E_DIR}/prometheus_e2e.sh ${BIN_DIR}
                                            ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e.prometheus_scrape PROPERTIES RUN_SERIAL TRUE TIMEOUT 180 LABELS e2e
                     SKIP_RETURN_CODE 77)

# Run ownership, outcomes on a full disk, a child with a bad configuration (issue #13).
add_test(NAME e2e.run_ownership COMMAND ${E2E_DIR}/ownership_e2e.sh ${BIN_DIR})
set_tests_properties(e2e.run_ownership PROPERTIES RUN_SERIAL TRUE TIMEOUT 180 LABELS e2e)
add_test(NAME e2e.full_disk COMMAND ${E2E_DIR}/full_disk_e2e.sh ${BIN_DIR})
set_tests_properties(e2e.full_disk PROPERTIES RUN_SERIAL TRUE TIMEOUT 180 LABELS e2e
                     SKIP_RETURN_CODE 77)
add_test(NAME e2e.bad_config_child COMMAND ${E2E_DIR}/bad_child_e2e.sh ${BIN_DIR})
set_tests_properties(e2e.bad_config_child PROPERTIES RUN_SERIAL TRUE TIMEOUT 90 LABELS e2e)

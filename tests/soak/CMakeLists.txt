# Soak (issue 30): `softarm train` with a random child SIGKILLed every 2-5 minutes and
# restarted by its supervisor, per-process RSS, fds, threads and run disk sampled every
# minute (tests/soak/soak.sh says what passes). Label `soak` only: never in the default
# runs; `ctest -L soak` runs the 10-minute version, SOAK_S=7200 the 2-hour one.
add_test(NAME soak.train_with_kills COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/soak.sh
                                           ${PROJECT_BINARY_DIR}/bin ${E2E_TASK_BOX})
set_tests_properties(soak.train_with_kills PROPERTIES RUN_SERIAL TRUE TIMEOUT 1500 LABELS soak)

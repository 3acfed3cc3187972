# Black-box tests of the `softarm` binary.
# Links the CLI itself to walk its command table (the --help test).
softarm_test(NAME cli_test SOURCES cli_test.cc DEPS softarm::nn softarm::agent softarm::cli_app)
target_include_directories(cli_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(cli_test PRIVATE SOFTARM_BIN="$<TARGET_FILE:softarm>")
add_dependencies(cli_test softarm softarm-learner softarm-worker softarm-evaluator)
softarm_test(NAME play_test SOURCES play_test.cc DEPS softarm::agent softarm::policy softarm::nn_codec TIMEOUT 300)
target_compile_definitions(play_test PRIVATE SOFTARM_BIN="$<TARGET_FILE:softarm>")
add_dependencies(play_test softarm)
# `softarm train` for a few seconds under a pseudo-terminal (about 25 s in all).
softarm_test(NAME train_pty_test SOURCES train_pty_test.cc DEPS util TIMEOUT 120 LABELS pty)
target_compile_definitions(train_pty_test PRIVATE SOFTARM_BIN="$<TARGET_FILE:softarm>")
add_dependencies(train_pty_test softarm softarm-learner softarm-worker softarm-evaluator)
softarm_test(NAME prometheus_exporter_test SOURCES prometheus_exporter_test.cc
             DEPS softarm::cli_monitor)
# `softarm drive`, `softarm rig` and `calibrate --rig` in process against a fake rig
# (tests/services/fake_rig.h) on the in-process transport.
softarm_test(NAME drive_rig_test SOURCES drive_rig_test.cc
             DEPS softarm::cli_app softarm::agent softarm::policy softarm::nn_codec TIMEOUT 120)
target_include_directories(drive_rig_test PRIVATE ${PROJECT_SOURCE_DIR})
# deploy/rig/sample_driver.py speaks the driver protocol (pytest, with the softarm package).
if(TARGET softarm_python)
  add_test(NAME cli.rig_sample_driver
           COMMAND ${PROJECT_SOURCE_DIR}/tests/python/run_pytest.sh ${Python_EXECUTABLE}
                   ${CMAKE_CURRENT_SOURCE_DIR}/rig_sample_driver_test.py)
  set_tests_properties(cli.rig_sample_driver PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1"
                       TIMEOUT 120 LABELS python SKIP_RETURN_CODE 77)
endif()
# drive, calibrate --rig, estop/release and SIGINT against the real softarm-rig over
# loopback DDS (about a minute); skipped until softarm-rig is built.
add_test(NAME net.drive_rig_e2e
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/drive_rig_e2e.sh ${PROJECT_BINARY_DIR}/bin
                 ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/python ${Python_EXECUTABLE})
set_tests_properties(net.drive_rig_e2e PROPERTIES RUN_SERIAL TRUE TIMEOUT 600 LABELS net
                     SKIP_RETURN_CODE 77)

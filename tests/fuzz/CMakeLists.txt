# libFuzzer targets of every reader of untrusted bytes: the six wire message decoders,
# policy files, checkpoints, configuration files and trajectory CSVs.
#
# Two modes:
# - SOFTARM_FUZZ=ON (a separate clang build dir; fuzz.sh makes <build>/fuzz): builds the
#   targets with -fsanitize=fuzzer,address,undefined over instrumented libraries.
# - the normal build: registers ctest tests (label `fuzz`) that configure and build that
#   dir with clang and run each target for a bounded number of inputs; without clang
#   they report themselves skipped.
set(SOFTARM_FUZZ_TARGETS
  fuzz_transitions fuzz_weights fuzz_metrics fuzz_report fuzz_policy_request
  fuzz_policy_reply fuzz_policy_file fuzz_checkpoint fuzz_config fuzz_trajectory)

if(SOFTARM_FUZZ)
  function(softarm_fuzz_target name)
    cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;DEFINES" ${ARGN})
    add_executable(${name} ${ARG_SOURCES})
    # protobuf for every target: fuzz_support.h silences its log (QuietProtobuf).
    target_link_libraries(${name} PRIVATE ${ARG_DEPS} protobuf::libprotobuf)
    target_compile_definitions(${name} PRIVATE ${ARG_DEFINES})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    softarm_target_settings(${name})
  endfunction()
  set(_wire_deps softarm::wire softarm::nn_codec softarm::wire_testing softarm::rl)
  set(_n 1)
  foreach(msg transitions weights metrics report policy_request policy_reply)
    softarm_fuzz_target(fuzz_${msg} SOURCES fuzz_wire.cc DEPS ${_wire_deps}
                        DEFINES SOFTARM_FUZZ_MESSAGE=${_n})
    math(EXPR _n "${_n} + 1")
  endforeach()
  softarm_fuzz_target(fuzz_policy_file SOURCES fuzz_policy_file.cc DEPS softarm::policy softarm::nn_codec)
  softarm_fuzz_target(fuzz_checkpoint SOURCES fuzz_checkpoint.cc DEPS softarm::rl softarm::util)
  softarm_fuzz_target(fuzz_config SOURCES fuzz_config.cc DEPS softarm::service_common)
  softarm_fuzz_target(fuzz_trajectory SOURCES fuzz_trajectory.cc DEPS softarm::cli_trajectory)
  add_custom_target(fuzz_all DEPENDS ${SOFTARM_FUZZ_TARGETS})
else()
  set(_fuzz_dir ${PROJECT_BINARY_DIR}/fuzz)
  set(_script ${CMAKE_CURRENT_SOURCE_DIR}/fuzz.sh)
  add_test(NAME fuzz.build COMMAND ${_script} build ${PROJECT_SOURCE_DIR} ${_fuzz_dir})
  set_tests_properties(fuzz.build PROPERTIES FIXTURES_SETUP fuzz_build LABELS fuzz
                       SKIP_RETURN_CODE 77 TIMEOUT 1800 RUN_SERIAL TRUE)
  foreach(target ${SOFTARM_FUZZ_TARGETS})
    # A config input costs a whole configuration load (about 15 ms under the sanitizers
    # here, 65 inputs/s on 2026-12-17, was about 180/s); fewer inputs keep it in its timeout.
    set(_runs 20000)
    if(target STREQUAL "fuzz_config")
      set(_runs 5000)
    endif()
    add_test(NAME fuzz.${target}
             COMMAND ${_script} run ${PROJECT_SOURCE_DIR} ${_fuzz_dir} ${target} ${_runs})
    set_tests_properties(fuzz.${target} PROPERTIES FIXTURES_REQUIRED fuzz_build LABELS fuzz
                         SKIP_RETURN_CODE 77 TIMEOUT 300)
  endforeach()
endif()

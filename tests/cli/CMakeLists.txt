# Black-box tests of the `softarm` binary.
softarm_test(NAME cli_test SOURCES cli_test.cc)
target_compile_definitions(cli_test PRIVATE SOFTARM_BIN="$<TARGET_FILE:softarm>")
add_dependencies(cli_test softarm softarm-learner softarm-worker softarm-evaluator)
softarm_test(NAME play_test SOURCES play_test.cc DEPS softarm::agent softarm::wire_codecs TIMEOUT 300)
target_compile_definitions(play_test PRIVATE SOFTARM_BIN="$<TARGET_FILE:softarm>")
add_dependencies(play_test softarm)

# Tests mirror libs/: tests/<lib>/ holds the tests of libs/<lib>/.
add_subdirectory(util)
add_subdirectory(nn)
add_subdirectory(arm)
add_subdirectory(env)
add_subdirectory(eval)
add_subdirectory(transport)
add_subdirectory(cli)
add_subdirectory(rl)

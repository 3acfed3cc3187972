# Floors of the system, lowest first (see docs/architecture.md).
add_subdirectory(util)
add_subdirectory(nn)
add_subdirectory(arm)
add_subdirectory(env)
add_subdirectory(eval)
add_subdirectory(transport)
add_subdirectory(rl)
add_subdirectory(agent)

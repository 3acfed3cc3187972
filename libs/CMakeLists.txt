# Floors of the system, lowest first (see docs/architecture.md).
add_subdirectory(util)
add_subdirectory(config)
# The message schemas (softarm::wire, proto only) sit right above util; the codec
# targets of libs/wire link the floors they convert from (see libs/wire/CMakeLists.txt).
add_subdirectory(wire)
add_subdirectory(plot)
add_subdirectory(nn)
add_subdirectory(arm)
add_subdirectory(calib)
add_subdirectory(env)
add_subdirectory(eval)
add_subdirectory(transport)
add_subdirectory(security)
add_subdirectory(rl)
add_subdirectory(agent)
add_subdirectory(report)
add_subdirectory(export)

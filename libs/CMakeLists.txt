# Floors of the system, lowest first (see docs/architecture.md).
add_subdirectory(util)
add_subdirectory(config)
# The message schemas (softarm::wire) need protobuf alone; each codec sits with the
# types it builds (nn_codec in libs/nn, libs/rl, libs/eval, libs/policy).
add_subdirectory(wire)
add_subdirectory(plot)
add_subdirectory(nn)
add_subdirectory(arm)
add_subdirectory(calib)
add_subdirectory(env)
add_subdirectory(eval)
add_subdirectory(policy)
add_subdirectory(transport)
add_subdirectory(security)
add_subdirectory(rl)
add_subdirectory(agent)
add_subdirectory(report)
add_subdirectory(export)

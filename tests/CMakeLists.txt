# Tests mirror libs/: tests/<lib>/ holds the tests of libs/<lib>/.
add_subdirectory(layering)
add_subdirectory(util)
add_subdirectory(config)
add_subdirectory(wire)
add_subdirectory(plot)
add_subdirectory(nn)
add_subdirectory(actuation)
add_subdirectory(arm)
add_subdirectory(calib)
add_subdirectory(export)
add_subdirectory(env)
add_subdirectory(eval)
add_subdirectory(policy)
add_subdirectory(agent)
add_subdirectory(transport)
add_subdirectory(security)
add_subdirectory(report)
add_subdirectory(cli)
add_subdirectory(services)
add_subdirectory(train)
add_subdirectory(rl)
add_subdirectory(python)
# The system tests (e2e, net) learn in the paper's task box with the paper's suite (fast
# and well-measured); the default preset's whole-workspace learning is measured in
# docs/tuning.md, not here.
set(E2E_TASK_BOX --env.task.whole_arm false --evaluator.heldout_count 20
    --evaluator.sequence_count 0 --evaluator.tracking_speeds 0.5 --evaluator.workspace_curves 0
    --train.stop_at_precision_goal false)
add_subdirectory(e2e)
add_subdirectory(net)
add_subdirectory(soak)
add_subdirectory(deploy)
add_subdirectory(fuzz)

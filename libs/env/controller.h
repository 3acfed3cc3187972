// What drives a batched environment: a callback that fills the actions of every env
// for its current state. An RL policy reads env.observations() (libs/policy,
// policy::PolicyController), the IK baseline reads lengths and targets
// (eval::IkBaselineController); the evaluation suite, play and the rig run either.
//
// Contract: `actions` holds num_envs x 6 values, row-major, each to be set in [-1, 1];
// a controller may keep state between calls (its own workspace) but must not step the
// env.
#ifndef SOFTARM_LIBS_ENV_CONTROLLER_H_
#define SOFTARM_LIBS_ENV_CONTROLLER_H_

#include <functional>
#include <span>

#include "libs/env/reach_env.h"

namespace softarm::env {

using Controller = std::function<void(const BatchedReachEnv& env, std::span<float> actions)>;

}  // namespace softarm::env

#endif  // SOFTARM_LIBS_ENV_CONTROLLER_H_

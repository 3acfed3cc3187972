// A trained actor as the controller of a batched environment: what the evaluator,
// `softarm play`, `plot-eval`, `report`, `calibrate --evaluate`, train's end-of-run
// figures and the reference trainer run to act with a policy, in one place beside the
// policy file that holds the actor.
//
// Contract: PolicyController() copies the actor; each call runs its forward pass on the
// envs' observations (deterministic: no exploration noise) and writes the first
// env::kActionDim outputs per env. Its workspace grows to the largest batch it has
// seen, then nothing allocates. Not thread-safe: one controller per thread. The actor
// must map env.obs_dim() inputs to env::kActionDim outputs (a policy file's actor and
// environment always do: policy::CheckPolicyFile()).
#ifndef SOFTARM_LIBS_POLICY_POLICY_CONTROLLER_H_
#define SOFTARM_LIBS_POLICY_POLICY_CONTROLLER_H_

#include "libs/env/controller.h"
#include "libs/nn/mlp.h"

namespace softarm::policy {

env::Controller PolicyController(const nn::Mlp& actor);

}  // namespace softarm::policy

#endif  // SOFTARM_LIBS_POLICY_POLICY_CONTROLLER_H_

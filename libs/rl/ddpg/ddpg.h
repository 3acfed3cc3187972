// "ddpg": the paper's DDPG (Lillicrap et al. 2016; the paper's Algorithm 1): one critic,
// the target bootstraps from Q'(s', mu'(s')), actor and targets step on every update.
//
// Contract: its validation refuses settings that ask for a TD3 fix (twin_critics,
// target_noise_std > 0, actor_delay != 1) and names algorithm td3 instead, so no setting
// is silently ignored. Everything else as rl::DeterministicActorCritic.
#ifndef SOFTARM_LIBS_RL_DDPG_DDPG_H_
#define SOFTARM_LIBS_RL_DDPG_DDPG_H_

#include "libs/rl/algorithm_registry.h"

namespace softarm::rl {

const AlgorithmRegistration& DdpgAlgorithm();

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_DDPG_DDPG_H_

// "td3": TD3 (Fujimoto et al. 2018), DDPG with three fixes, each set in LearnerSettings:
// twin_critics (the target takes the minimum of two critics), target_noise_std /
// target_noise_clip (target policy smoothing) and actor_delay (actor and targets step
// every actor_delay critic updates). With all three off it updates exactly as "ddpg".
//
// Contract: as rl::DeterministicActorCritic; the common validation already bounds the
// three settings.
#ifndef SOFTARM_LIBS_RL_TD3_TD3_H_
#define SOFTARM_LIBS_RL_TD3_TD3_H_

#include "libs/rl/algorithm_registry.h"

namespace softarm::rl {

const AlgorithmRegistration& Td3Algorithm();

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_TD3_TD3_H_

#include "libs/rl/ddpg/ddpg.h"

#include <memory>

#include "libs/rl/ddpg/deterministic_actor_critic.h"

namespace softarm::rl {
namespace {

constexpr std::string_view kName = "ddpg";

std::string ValidateDdpg(const LearnerSettings& s) {
  if (s.twin_critics || s.target_noise_std != 0.0f || s.actor_delay != 1) {
    return "algorithm ddpg has one critic, no target smoothing and no actor delay; "
           "twin_critics, target_noise_std and actor_delay are td3's (set algorithm td3)";
  }
  return {};
}

std::unique_ptr<Algorithm> CreateDdpg(const LearnerSettings& s) {
  ActorCriticOptions options;
  options.num_critics = 1;
  options.target_noise_std = 0.0f;
  options.actor_delay = 1;
  return std::make_unique<DeterministicActorCritic>(kName, s, options);
}

}  // namespace

const AlgorithmRegistration& DdpgAlgorithm() {
  static constexpr AlgorithmRegistration kRegistration = {
      kName, "DDPG as in the paper: one critic, actor and targets step every update", &ValidateDdpg,
      &CreateDdpg};
  return kRegistration;
}

}  // namespace softarm::rl

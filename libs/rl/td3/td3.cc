#include "libs/rl/td3/td3.h"

#include <memory>

#include "libs/rl/ddpg/deterministic_actor_critic.h"

namespace softarm::rl {
namespace {

constexpr std::string_view kName = "td3";

std::string ValidateTd3(const LearnerSettings&) { return {}; }

std::unique_ptr<Algorithm> CreateTd3(const LearnerSettings& s) {
  ActorCriticOptions options;
  options.num_critics = s.twin_critics ? 2 : 1;
  options.target_noise_std = s.target_noise_std;
  options.target_noise_clip = s.target_noise_clip;
  options.actor_delay = s.actor_delay;
  return std::make_unique<DeterministicActorCritic>(kName, s, options);
}

}  // namespace

const AlgorithmRegistration& Td3Algorithm() {
  static constexpr AlgorithmRegistration kRegistration = {
      kName, "TD3: DDPG with twin critics, target policy smoothing and a delayed actor",
      &ValidateTd3, &CreateTd3};
  return kRegistration;
}

}  // namespace softarm::rl

#include "libs/policy/policy_controller.h"

#include <cstddef>
#include <memory>

namespace softarm::policy {

env::Controller PolicyController(const nn::Mlp& actor) {
  auto net = std::make_shared<nn::Mlp>(actor);
  auto ws = std::make_shared<nn::MlpWorkspace>();
  return [net, ws](const env::BatchedReachEnv& env, std::span<float> actions) {
    const int n = env.num_envs();
    if (ws->max_batch() < n) *ws = nn::MlpWorkspace(*net, n);
    const nn::ConstMatrixView out =
        net->Forward(nn::ConstMatrixView(env.observations().data(), env.obs_dim(), n), ws.get());
    for (int e = 0; e < n; ++e) {
      for (int k = 0; k < env::kActionDim; ++k) {
        actions[static_cast<std::size_t>(e) * env::kActionDim + k] = out(k, e);
      }
    }
  };
}

}  // namespace softarm::policy

// Small learners and synthetic replay contents shared by the learner tests.
#ifndef SOFTARM_TESTS_RL_LEARNER_TEST_UTIL_H_
#define SOFTARM_TESTS_RL_LEARNER_TEST_UTIL_H_

#include <functional>
#include <vector>

#include "libs/rl/learner.h"

namespace softarm::rl::testing {

inline LearnerSettings SmallSettings(std::uint64_t seed = 1) {
  LearnerSettings s = *Preset("default");
  s.actor_hidden = {32, 32};
  s.critic_hidden = {32, 32};
  s.batch_size = 32;
  s.replay.capacity = 512;
  s.seed = seed;
  return s;
}

// The teacher action of chamber k for a transition's obs and action (test replays).
using TeacherLabel = std::function<float(const std::vector<float>& obs,
                                         const std::vector<float>& action, std::size_t k)>;

// Fills the replay with random but seeded transitions; with `teacher`, each carries the
// teacher action it gives.
inline void FillReplay(Learner* learner, int count, std::uint64_t seed,
                       const TeacherLabel& teacher = {}) {
  Rng rng(seed);
  const LearnerSettings& s = learner->settings();
  std::vector<float> obs(static_cast<std::size_t>(s.obs_dim)), next(obs.size()),
      action(static_cast<std::size_t>(s.action_dim)), taught(action.size());
  for (int i = 0; i < count; ++i) {
    for (float& x : obs) x = static_cast<float>(rng.Normal());
    for (float& x : next) x = static_cast<float>(rng.Normal());
    for (float& x : action) x = static_cast<float>(2 * rng.Uniform01() - 1);
    for (std::size_t k = 0; teacher && k < action.size(); ++k) taught[k] = teacher(obs, action, k);
    TransitionView t{obs, action, static_cast<float>(rng.Normal()), next, i % 7 == 0, 1 + i % 3};
    if (teacher) t.teacher_action = taught;
    learner->replay().Add(t);
  }
}

inline bool SameParams(const nn::Mlp& a, const nn::Mlp& b) {
  return a.num_params() == b.num_params() &&
         std::equal(a.params().begin(), a.params().end(), b.params().begin(),
                    [](float x, float y) { return std::memcmp(&x, &y, sizeof(float)) == 0; });
}

inline bool SameLearnerWeights(const Learner& a, const Learner& b) {
  if (!SameParams(a.actor(), b.actor()) || !SameParams(a.target_actor(), b.target_actor()) ||
      a.num_critics() != b.num_critics()) {
    return false;
  }
  for (int k = 0; k < a.num_critics(); ++k) {
    if (!SameParams(a.critic(k), b.critic(k)) ||
        !SameParams(a.target_critic(k), b.target_critic(k))) {
      return false;
    }
  }
  return true;
}

}  // namespace softarm::rl::testing

#endif  // SOFTARM_TESTS_RL_LEARNER_TEST_UTIL_H_

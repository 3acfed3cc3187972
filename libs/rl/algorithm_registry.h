// The algorithms the learner can run, by name: each algorithm's folder (libs/rl/ddpg/,
// libs/rl/td3/, ...) defines one AlgorithmRegistration, and algorithm_registry.cc lists
// them. LearnerSettings::algorithm picks one.
//
// Contract: the list is fixed at build time and immutable, so every function here is
// thread-safe and never blocks. FindAlgorithm() returns nullptr for an unknown name;
// MakeAlgorithm() throws std::invalid_argument naming the known algorithms for an
// unknown one (settings are otherwise assumed to have passed Validate()).
#ifndef SOFTARM_LIBS_RL_ALGORITHM_REGISTRY_H_
#define SOFTARM_LIBS_RL_ALGORITHM_REGISTRY_H_

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "libs/rl/algorithm.h"
#include "libs/rl/learner_settings.h"

namespace softarm::rl {

struct AlgorithmRegistration {
  // Key of LearnerSettings::algorithm and of checkpoints; lower case, never renamed.
  std::string_view name;
  // One line for listings (--help, docs).
  std::string_view summary;
  // The algorithm's own checks of settings that passed the common ones: empty when
  // usable, else the first problem.
  std::string (*validate)(const LearnerSettings& settings);
  // Builds the algorithm (networks initialised from the settings' seed).
  std::unique_ptr<Algorithm> (*create)(const LearnerSettings& settings);
};

// Every registered algorithm, sorted by name.
std::span<const AlgorithmRegistration* const> Algorithms();
// Their names, sorted ("ddpg", "td3").
std::vector<std::string> AlgorithmNames();
// The names joined with ", " for messages.
std::string AlgorithmNameList();
const AlgorithmRegistration* FindAlgorithm(std::string_view name);
std::unique_ptr<Algorithm> MakeAlgorithm(const LearnerSettings& settings);

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_ALGORITHM_REGISTRY_H_

#include "libs/rl/algorithm_registry.h"

#include <stdexcept>

#include "libs/rl/ddpg/ddpg.h"
#include "libs/rl/td3/td3.h"

namespace softarm::rl {

// The one registration an algorithm needs, sorted by name. An explicit list rather than
// static self-registration: a static library drops object files nothing references, so
// a self-registering algorithm would vanish from binaries unless every one of them linked
// with --whole-archive. Function-local, so no static initialisation order applies.
std::span<const AlgorithmRegistration* const> Algorithms() {
  static const AlgorithmRegistration* const kAlgorithms[] = {
      &DdpgAlgorithm(),
      &Td3Algorithm(),
  };
  return kAlgorithms;
}

std::vector<std::string> AlgorithmNames() {
  std::vector<std::string> names;
  for (const AlgorithmRegistration* a : Algorithms()) names.emplace_back(a->name);
  return names;
}

std::string AlgorithmNameList() {
  std::string out;
  for (const AlgorithmRegistration* a : Algorithms()) {
    if (!out.empty()) out += ", ";
    out += a->name;
  }
  return out;
}

const AlgorithmRegistration* FindAlgorithm(std::string_view name) {
  for (const AlgorithmRegistration* a : Algorithms()) {
    if (a->name == name) return a;
  }
  return nullptr;
}

std::unique_ptr<Algorithm> MakeAlgorithm(const LearnerSettings& settings) {
  const AlgorithmRegistration* registration = FindAlgorithm(settings.algorithm);
  if (registration == nullptr) {
    throw std::invalid_argument("unknown learner algorithm '" + settings.algorithm +
                                "' (known: " + AlgorithmNameList() + ")");
  }
  return registration->create(settings);
}

}  // namespace softarm::rl

// Seeded random streams whose state can be saved and restored exactly.
//
// Contract: an Rng wraps std::mt19937_64, whose output sequence the C++ standard fixes,
// and derives every distribution here by hand (std:: distributions are implementation-
// defined and some cache values outside the engine), so a seed gives the same numbers on
// every standard library and SaveState()/LoadState() capture everything. LoadState()
// refuses malformed text and leaves the stream untouched. Not thread-safe.
#ifndef SOFTARM_LIBS_RL_RNG_H_
#define SOFTARM_LIBS_RL_RNG_H_

#include <cstdint>
#include <random>
#include <string>

#include "libs/util/result.h"

namespace softarm::rl {

// A well-mixed seed for stream `stream` of a run seeded with `seed` (splitmix64), so the
// learner's streams (init, sampling, target noise, ...) are independent but reproducible.
std::uint64_t DeriveSeed(std::uint64_t seed, std::uint64_t stream);

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) : engine_(seed) {}

  std::uint64_t Next() { return engine_(); }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  // Uniform integer in [0, n), unbiased (Lemire's multiply-and-reject); n > 0.
  std::uint64_t UniformInt(std::uint64_t n);
  // Standard normal by Box-Muller; uses two draws per value and caches nothing.
  double Normal();

  std::mt19937_64& engine() { return engine_; }

  // The engine's state as the standard's text form.
  std::string SaveState() const;
  util::Status LoadState(const std::string& text);  // BadInput for malformed text

 private:
  std::mt19937_64 engine_;
};

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_RNG_H_

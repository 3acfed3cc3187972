#include "libs/rl/rng.h"

#include <cmath>
#include <numbers>
#include <sstream>

namespace softarm::rl {

std::uint64_t DeriveSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

namespace {
__extension__ typedef unsigned __int128 Uint128;
}  // namespace

std::uint64_t Rng::UniformInt(std::uint64_t n) {
  Uint128 m = static_cast<Uint128>(engine_()) * n;
  auto low = static_cast<std::uint64_t>(m);
  if (low < n) {
    const std::uint64_t threshold = (0 - n) % n;
    while (low < threshold) {
      m = static_cast<Uint128>(engine_()) * n;
      low = static_cast<std::uint64_t>(m);
    }
  }
  return static_cast<std::uint64_t>(m >> 64);
}

double Rng::Normal() {
  // 1 - U keeps the logarithm's argument in (0, 1].
  const double u1 = 1.0 - Uniform01();
  const double u2 = Uniform01();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

std::string Rng::SaveState() const {
  std::ostringstream out;
  out << engine_;
  return out.str();
}

util::Status Rng::LoadState(const std::string& text) {
  std::istringstream in(text);
  std::mt19937_64 engine;
  in >> engine;
  if (in.fail()) {
    return util::BadInput("random stream state does not parse");
  }
  in >> std::ws;
  if (!in.eof()) {
    return util::BadInput("random stream state has trailing data");
  }
  engine_ = engine;
  return util::OkStatus();
}

}  // namespace softarm::rl

#include "libs/rl/checkpoint_rotation.h"

#include <algorithm>
#include <cstdio>

namespace softarm::rl {

namespace fs = std::filesystem;

CheckpointRotation::CheckpointRotation(fs::path dir, int keep)
    : dir_(std::move(dir)), keep_(std::max(keep, 1)) {}

std::string CheckpointRotation::FileName(std::int64_t updates) {
  char name[64];
  std::snprintf(name, sizeof(name), "learner-%012lld.ckpt", static_cast<long long>(updates));
  return name;
}

std::vector<fs::path> CheckpointRotation::NewestFirst() const {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir_, ec)) {
    const std::string name = e.path().filename().string();
    if (name.starts_with("learner-") && name.ends_with(".ckpt")) out.push_back(e.path());
  }
  std::sort(out.rbegin(), out.rend());
  return out;
}

int CheckpointRotation::Prune() const {
  const std::vector<fs::path> all = NewestFirst();
  int removed = 0;
  for (std::size_t i = static_cast<std::size_t>(keep_); i < all.size(); ++i) {
    std::error_code ec;
    if (fs::remove(all[i], ec)) ++removed;
  }
  return removed;
}

}  // namespace softarm::rl

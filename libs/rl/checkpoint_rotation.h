// The learner's checkpoint folder: files learner-<updates, 12 digits>.ckpt, found newest
// first, and rotation that keeps only the newest few.
//
// Contract: NewestFirst() lists the folder's checkpoint files (names only decide: other
// files are never touched; a missing folder lists nothing). PathFor() names the file of
// a given update count; zero padding makes lexical order numeric order. Prune() deletes
// all but the newest `keep` and returns how many it removed; a file that cannot be
// removed is skipped (the next Prune() tries again). Nothing throws; no file contents are
// read here (framing is checkpoint.h, contents rl::Learner).
#ifndef SOFTARM_LIBS_RL_CHECKPOINT_ROTATION_H_
#define SOFTARM_LIBS_RL_CHECKPOINT_ROTATION_H_

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace softarm::rl {

class CheckpointRotation {
 public:
  CheckpointRotation(std::filesystem::path dir, int keep);

  const std::filesystem::path& dir() const { return dir_; }
  // "learner-000000012345.ckpt"
  static std::string FileName(std::int64_t updates);
  std::filesystem::path PathFor(std::int64_t updates) const { return dir_ / FileName(updates); }
  std::vector<std::filesystem::path> NewestFirst() const;
  int Prune() const;

 private:
  std::filesystem::path dir_;
  int keep_;
};

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_CHECKPOINT_ROTATION_H_

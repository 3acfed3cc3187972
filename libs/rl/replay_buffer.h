// Experience replay: a fixed-capacity ring of transitions with uniform or prioritized
// (proportional, Schaul et al. 2016) sampling.
//
// Contract: the constructor allocates the whole ring up front (untouched pages are
// committed lazily by the OS) after checking the bytes needed against the configured
// share of /proc/meminfo's MemAvailable; a ring that does not fit throws
// std::runtime_error naming the bytes needed and available. Add() overwrites the oldest
// transition once full. Sample() and UpdatePriorities() never allocate; they write into a
// caller-owned Batch. Sampling is driven by one seeded Rng: the same seed and the same
// calls give the same batches. Not thread-safe: the learner owns it.
#ifndef SOFTARM_LIBS_RL_REPLAY_BUFFER_H_
#define SOFTARM_LIBS_RL_REPLAY_BUFFER_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "libs/rl/rng.h"
#include "libs/rl/sum_tree.h"
#include "libs/rl/transition.h"
#include "libs/util/result.h"

namespace softarm::proto {
class ReplayState;
}

namespace softarm::rl {

struct ReplaySettings {
  // Transitions kept; the oldest is overwritten when full. The paper uses 1e8.
  std::int64_t capacity = 1'000'000;
  // Length of an observation (the paper's MDP: 9).
  int obs_dim = 9;
  // Length of an action (6 chamber-length increments).
  int action_dim = 6;
  // Proportional prioritized replay instead of uniform sampling.
  bool prioritized = false;
  // Priority exponent: P(i) ~ p_i^alpha; 0 is uniform.
  double alpha = 0.6;
  // Initial importance-sampling exponent, annealed linearly to 1.
  double beta0 = 0.4;
  // Sample() calls over which beta reaches 1.
  std::int64_t beta_anneal_samples = 100'000;
  // Added to |TD error| so that no transition becomes unsampleable.
  double priority_epsilon = 1e-6;
  // Also store each transition's teacher action (TransitionView::teacher_action) and
  // fill Batch::teacher_action / has_teacher from it.
  bool teacher_actions = false;
  // Largest share of MemAvailable the ring may take; larger capacities are refused.
  double max_memory_fraction = 0.8;
};

// Bytes one stored transition takes (all arrays, plus the sum-tree share when
// prioritized).
std::uint64_t ReplayBytesPerTransition(const ReplaySettings& settings);
// Bytes the whole ring allocates at this capacity.
std::uint64_t ReplayBytesNeeded(const ReplaySettings& settings);
// MemAvailable from /proc/meminfo in bytes; nullopt when unreadable.
std::optional<std::uint64_t> MemAvailableBytes();
// The largest capacity <= settings.capacity whose ring fits in max_memory_fraction of
// `available` bytes.
std::int64_t LargestFittingCapacity(const ReplaySettings& settings, std::uint64_t available);
// Empty when the ring fits in memory, else the message the constructor throws.
std::string CheckReplayFits(const ReplaySettings& settings);

class ReplayBuffer : public TransitionSink {
 public:
  // Throws std::invalid_argument on bad settings and std::runtime_error when the ring
  // does not fit (see CheckReplayFits()).
  ReplayBuffer(const ReplaySettings& settings, std::uint64_t seed);

  void Add(const TransitionView& transition) override;

  // Fills batch->size = batch_size samples (batch_size <= batch->max_batch()). Returns
  // false, leaving *batch as it was, when the buffer is empty.
  bool Sample(int batch_size, Batch* batch);
  // Sets the priorities of the batch's samples from their TD errors
  // (p = (|td| + epsilon)^alpha). No-op for uniform replay. Non-finite errors are ignored.
  void UpdatePriorities(std::span<const std::int64_t> index, std::span<const float> td_error);

  std::int64_t size() const { return size_; }
  std::int64_t capacity() const { return settings_.capacity; }
  std::int64_t total_added() const { return total_added_; }
  const ReplaySettings& settings() const { return settings_; }
  // The current importance-sampling exponent.
  double beta() const;
  double priority(std::int64_t slot) const { return tree_.Get(static_cast<std::size_t>(slot)); }

  // Checkpoint support: the ring's scalars (and the raw section's length) go to
  // `state`; AppendRaw() appends the filled slots' contents as little-endian arrays
  // (layout in replay_buffer.cc) straight into the file image, so a multi-GiB ring is
  // not copied twice.
  void SaveState(proto::ReplayState* state) const;
  void AppendRaw(std::string* out) const;
  std::size_t RawBytes() const { return RawBytes(size_); }
  // Checks that a saved state fits this buffer (dims, prioritized flag, consistent
  // ring indices, raw length, finite priorities) without changing anything.
  util::Status CheckState(const proto::ReplayState& state, std::string_view raw) const;
  // Applies a state that passed CheckState(); cannot fail. Same capacity: slot for slot
  // (sampling resumes bit for bit). Another capacity: the newest min(size, capacity)
  // transitions, oldest first; counters and the RNG are restored either way.
  void ApplyState(const proto::ReplayState& state, std::string_view raw);

 private:
  std::size_t RawBytes(std::int64_t size) const {
    return RawBytesFor(size, settings_.teacher_actions);
  }
  // ApplyState()'s teacher arrays: `keep` slots from `first` on, of a saved ring of
  // `ring` slots whose raw teacher section (n slots) starts `raw`.
  void ApplyTeacher(bool saved, std::string_view raw, std::size_t n, std::size_t first,
                    std::size_t keep, std::size_t ring);
  // The raw section of `size` slots, with or without the teacher arrays.
  std::size_t RawBytesFor(std::int64_t size, bool teacher_actions) const;

  ReplaySettings settings_;
  Rng rng_;
  std::int64_t size_ = 0;
  std::int64_t next_ = 0;
  std::int64_t total_added_ = 0;
  std::int64_t sample_calls_ = 0;
  double max_priority_ = 1.0;
  std::unique_ptr<float[]> obs_, action_, reward_, next_obs_;
  std::unique_ptr<std::uint8_t[]> terminal_, steps_;
  std::unique_ptr<float[]> teacher_;  // with settings_.teacher_actions
  std::unique_ptr<std::uint8_t[]> has_teacher_;
  SumTree tree_;
};

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_REPLAY_BUFFER_H_

// Samples-per-insert rate limiter (after Reverb's SampleToInsertRatio): keeps the
// learner's sampling within an error band around a fixed ratio to the data inserted, so
// updates neither starve (too few inserts) nor run away (re-sampling stale data).
//
// With diff = inserts * samples_per_insert - samples and
// offset = samples_per_insert * min_size_to_sample:
//   sampling n is allowed when inserts >= min_size_to_sample and diff - n >= offset - error_buffer,
//   inserting n is allowed when diff + n * samples_per_insert <= offset + error_buffer.
// A caller that may not insert holds its data (back-pressure); one that may not sample
// waits for data. Contract: not thread-safe, plain counters, never blocks by itself.
#ifndef SOFTARM_LIBS_AGENT_RATE_LIMITER_H_
#define SOFTARM_LIBS_AGENT_RATE_LIMITER_H_

#include <cstdint>
#include <optional>
#include <string>

#include "libs/config/keys.h"

namespace softarm::agent {

struct RateLimiterSettings {
  // Transitions sampled by updates per transition inserted (replay ratio).
  double samples_per_insert = 32.0;
  // No update before the replay holds this many transitions.
  std::int64_t min_size_to_sample = 5000;
  // Allowed drift from the exact ratio, in samples (one update samples batch_size).
  double error_buffer = 2048.0;

  // nullopt when valid, else the first problem of RateLimiterSettingsKeys()'s checks,
  // naming the key as mounted ("rate.<key>").
  std::optional<std::string> Validate() const;
};

// The configuration keys of RateLimiterSettings (mounted as "rate.*").
config::Keys<RateLimiterSettings> RateLimiterSettingsKeys();

class RateLimiter {
 public:
  explicit RateLimiter(const RateLimiterSettings& settings) : settings_(settings) {}

  bool CanSample(std::int64_t n) const;
  bool CanInsert(std::int64_t n) const;
  void Inserted(std::int64_t n) { inserts_ += n; }
  void Sampled(std::int64_t n) { samples_ += n; }

  std::int64_t inserts() const { return inserts_; }
  std::int64_t samples() const { return samples_; }
  // The ratio achieved so far (samples / inserts), 0 before the first insert.
  double achieved_ratio() const {
    return inserts_ > 0 ? static_cast<double>(samples_) / static_cast<double>(inserts_) : 0.0;
  }
  const RateLimiterSettings& settings() const { return settings_; }
  // Restores the counters (checkpoints).
  void Restore(std::int64_t inserts, std::int64_t samples) {
    inserts_ = inserts;
    samples_ = samples;
  }

 private:
  double Diff() const {
    return static_cast<double>(inserts_) * settings_.samples_per_insert -
           static_cast<double>(samples_);
  }
  double Offset() const {
    return settings_.samples_per_insert * static_cast<double>(settings_.min_size_to_sample);
  }

  RateLimiterSettings settings_;
  std::int64_t inserts_ = 0;
  std::int64_t samples_ = 0;
};

}  // namespace softarm::agent

#endif  // SOFTARM_LIBS_AGENT_RATE_LIMITER_H_

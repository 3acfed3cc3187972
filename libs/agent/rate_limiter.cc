#include "libs/agent/rate_limiter.h"

#include "libs/config/loader.h"

namespace softarm::agent {

std::optional<std::string> RateLimiterSettings::Validate() const {
  // The ranges live on the keys; settings built in code pass the same ones.
  static const config::Keys<RateLimiterSettings> keys = RateLimiterSettingsKeys();
  return config::FirstProblem(keys, *this, "rate.");
}

bool RateLimiter::CanSample(std::int64_t n) const {
  if (inserts_ < settings_.min_size_to_sample) return false;
  return Diff() - static_cast<double>(n) >= Offset() - settings_.error_buffer;
}

bool RateLimiter::CanInsert(std::int64_t n) const {
  // Before sampling may start, inserting is always allowed (the learner is waiting).
  if (inserts_ + n <= settings_.min_size_to_sample) return true;
  return Diff() + static_cast<double>(n) * settings_.samples_per_insert <=
         Offset() + settings_.error_buffer;
}

config::Keys<RateLimiterSettings> RateLimiterSettingsKeys() {
  using S = RateLimiterSettings;
  config::Keys<S> keys;
  keys.Add("samples_per_insert", &S::samples_per_insert,
           "replay ratio: samples per inserted transition", config::InRange(1e-6, 1e6))
      .Add("min_replay", &S::min_size_to_sample, "transitions before the first update",
           config::AtLeast<std::int64_t>(1))
      .Add("error_buffer", &S::error_buffer, "allowed drift from the ratio, in samples",
           config::AtLeast(1.0));
  return keys;
}

}  // namespace softarm::agent

#include "libs/wire/transitions.h"

#include <cstddef>
#include <string>
#include <utility>

#include "libs/wire/checks.h"

namespace softarm::wire {

using internal::AllFinite;
using internal::SizeDetail;

Verdict ValidateTransitionBatch(const proto::TransitionBatch& batch, const Limits& limits) {
  if (Verdict v = internal::CheckSchema(batch.schema_version()); !v.ok) return v;
  if (batch.worker_id().empty()) return Verdict::Reject(RejectReason::kBadShape, "no worker_id");
  if (batch.worker_incarnation().size() > limits.max_identity_field_bytes) {
    return Verdict::Reject(RejectReason::kBadShape, "worker_incarnation too long");
  }
  if (batch.obs_dim() == 0 || batch.obs_dim() > limits.max_obs_dim || batch.action_dim() == 0 ||
      batch.action_dim() > limits.max_action_dim || batch.count() == 0 ||
      batch.count() > limits.max_batch_count) {
    return Verdict::Reject(RejectReason::kBadShape,
                           "dims obs " + std::to_string(batch.obs_dim()) + " action " +
                               std::to_string(batch.action_dim()) + " count " +
                               std::to_string(batch.count()) + " out of range");
  }
  const std::size_t n = batch.count();
  const std::size_t obs = n * batch.obs_dim();
  const std::size_t act = n * batch.action_dim();
  struct Expect {
    const char* field;
    std::size_t got;
    std::size_t want;
  };
  const Expect sizes[] = {
      {"obs", static_cast<std::size_t>(batch.obs_size()), obs},
      {"next_obs", static_cast<std::size_t>(batch.next_obs_size()), obs},
      {"action", static_cast<std::size_t>(batch.action_size()), act},
      {"reward", static_cast<std::size_t>(batch.reward_size()), n},
      {"terminal", batch.terminal().size(), n},
      {"truncated", batch.truncated().size(), n},
  };
  for (const Expect& e : sizes) {
    if (e.got != e.want)
      return Verdict::Reject(RejectReason::kBadShape, SizeDetail(e.field, e.got, e.want));
  }
  // Optional per-transition fields: absent, or one entry (goal: three) per transition.
  const Expect optional_sizes[] = {
      {"goal", static_cast<std::size_t>(batch.goal_size()), 3 * n},
      {"episode_id", static_cast<std::size_t>(batch.episode_id_size()), n},
      {"step", static_cast<std::size_t>(batch.step_size()), n},
      {"horizon", batch.horizon().size(), n},
      {"teacher_action", static_cast<std::size_t>(batch.teacher_action_size()), act},
  };
  for (const Expect& e : optional_sizes) {
    if (e.got != 0 && e.got != e.want) {
      return Verdict::Reject(RejectReason::kBadShape, SizeDetail(e.field, e.got, e.want));
    }
  }
  // An n-step transition spans 1..255 steps; 0 would bootstrap from the wrong state.
  for (char h : batch.horizon()) {
    if (static_cast<unsigned char>(h) < 1) {
      return Verdict::Reject(RejectReason::kOutOfBounds, "horizon byte 0 (must be 1..255)");
    }
  }
  if (!AllFinite(batch.obs()) || !AllFinite(batch.next_obs()) || !AllFinite(batch.action()) ||
      !AllFinite(batch.reward()) || !AllFinite(batch.goal()) ||
      !AllFinite(batch.teacher_action())) {
    return Verdict::Reject(RejectReason::kNonFinite, "non-finite value in a transition");
  }
  // The teacher's actions are what the actor loss pulls towards: bounded like the actions.
  for (const auto& [values, what] : {std::pair{&batch.action(), "action "},
                                     std::pair{&batch.teacher_action(), "teacher action "}}) {
    for (float a : *values) {
      if (a < -1.0f || a > 1.0f) {
        return Verdict::Reject(RejectReason::kOutOfBounds,
                               what + std::to_string(a) + " outside [-1, 1]");
      }
    }
  }
  for (float r : batch.reward()) {
    if (r < limits.reward_min || r > limits.reward_max) {
      return Verdict::Reject(RejectReason::kOutOfBounds,
                             "reward " + std::to_string(r) + " outside limits");
    }
  }
  for (const std::string* flags : {&batch.terminal(), &batch.truncated()}) {
    for (char c : *flags) {
      if (c != 0 && c != 1) return Verdict::Reject(RejectReason::kOutOfBounds, "flag byte not 0/1");
    }
  }
  return Verdict::Ok();
}

}  // namespace softarm::wire

#include "services/common/incarnation.h"

#include <algorithm>

#include "services/common/process_identity.h"

namespace softarm::services {

IncarnationFollower::Decision IncarnationFollower::Consider(const proto::ActorWeights& w) {
  const std::string& incarnation = w.sender().incarnation();
  std::lock_guard lock(mu_);
  Decision d;
  if (!following_) {
    following_ = true;
    current_ = incarnation;
    max_updates_ = w.updates();
    d.accept = true;
    d.log = "following learner " + Describe(w.sender());
    return d;
  }
  if (incarnation == current_) {
    max_updates_ = std::max(max_updates_, w.updates());
    d.accept = true;
    return d;
  }
  std::string why;
  if (w.previous_incarnation() != current_ || current_.empty()) {
    why = "it is not the successor of the followed learner (it names '" +
          w.previous_incarnation().substr(0, 8) + "' as its predecessor, followed is '" +
          current_.substr(0, 8) + "')";
  } else if (w.resumed_updates() > max_updates_ + slack_) {
    why = "it claims to resume from " + std::to_string(w.resumed_updates()) +
          " updates, but its predecessor announced at most " + std::to_string(max_updates_);
  }
  if (why.empty()) {
    d.accept = d.switched = true;
    d.log = "following the successor learner " + Describe(w.sender()) + " (resumed from " +
            std::to_string(w.resumed_updates()) + " updates)";
    current_ = incarnation;
    max_updates_ = w.updates();
    return d;
  }
  ++refused_;
  if (foreign_.insert(incarnation).second) {
    d.log = "ignoring weights of learner " + Describe(w.sender()) + ": " + why;
  }
  return d;
}

std::string IncarnationFollower::followed() const {
  std::lock_guard lock(mu_);
  return current_;
}

std::uint64_t IncarnationFollower::refused() const {
  std::lock_guard lock(mu_);
  return refused_;
}

std::uint64_t IncarnationFollower::foreign() const {
  std::lock_guard lock(mu_);
  return foreign_.size();
}

}  // namespace softarm::services

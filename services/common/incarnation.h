// Which learner a worker or the evaluator listens to: one incarnation at a time, and
// only its proven successor after it.
//
// A learner's incarnation is the random id in ActorWeights.sender (one per process
// start). A learner holds <run>/learner.lock (run_lock.h) and announces, in every
// weights message, the incarnation that held the lock before it (previous_incarnation)
// and the updates of the checkpoint it resumed from (resumed_updates).
//
// Contract: Consider() decides for one weights message:
// - nothing followed yet: follow its incarnation (the first learner heard);
// - the followed incarnation: accept;
// - another incarnation that names the followed one as previous_incarnation and
//   resumed from at most the updates the followed one announced plus `slack_updates`
//   (a checkpoint written after the last weights that arrived): switch to it, accept;
// - anything else (a foreign learner, one that claims more updates than its
//   predecessor ever reached, e.g. a forged checkpoint claiming 1e9): refuse.
// A refusal is counted, and its reason is returned once per foreign incarnation (for
// the log). This is a defence against mistakes and stray processes, not against a
// forger on the network, who can copy any field: that needs DDS Security
// (docs/security.md). Thread-safe.
#ifndef SOFTARM_SERVICES_COMMON_INCARNATION_H_
#define SOFTARM_SERVICES_COMMON_INCARNATION_H_

#include <cstdint>
#include <mutex>
#include <set>
#include <string>

#include "proto/weights.pb.h"

namespace softarm::services {

// The slack for a follower of a learner that publishes every `publish_every_updates`: a
// checkpoint can be written up to one publish period plus an update burst after the last
// weights a follower received (the learner announces its weights before it saves).
inline std::uint64_t FollowerSlackUpdates(int publish_every_updates) {
  return 2 * static_cast<std::uint64_t>(publish_every_updates > 0 ? publish_every_updates : 0) + 64;
}

class IncarnationFollower {
 public:
  explicit IncarnationFollower(std::uint64_t slack_updates) : slack_(slack_updates) {}

  struct Decision {
    bool accept = false;
    bool switched = false;  // accepted as the successor of the followed incarnation
    std::string log;        // non-empty once per new foreign incarnation or switch
  };
  Decision Consider(const proto::ActorWeights& w);

  std::string followed() const;
  std::uint64_t refused() const;
  // Foreign incarnations seen so far.
  std::uint64_t foreign() const;

 private:
  const std::uint64_t slack_;
  mutable std::mutex mu_;
  bool following_ = false;
  std::string current_;
  std::uint64_t max_updates_ = 0;
  std::uint64_t refused_ = 0;
  std::set<std::string> foreign_;
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_COMMON_INCARNATION_H_

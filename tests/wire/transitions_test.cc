// ValidateTransitionBatch: every way a batch is refused, with its reason and wording.
#include "libs/wire/transitions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "libs/wire/sample_messages.h"

namespace softarm::wire {
namespace {

const Limits kLimits;

// Expects a refusal for `reason` whose detail mentions `fragment`.
void ExpectRejected(const proto::TransitionBatch& b, RejectReason reason,
                    const std::string& fragment, const Limits& limits = kLimits) {
  const Verdict v = ValidateTransitionBatch(b, limits);
  ASSERT_FALSE(v.ok);
  EXPECT_EQ(v.reason, reason) << v.detail;
  EXPECT_NE(v.detail.find(fragment), std::string::npos) << v.detail;
}

TEST(TransitionsTest, SampleBatchIsAccepted) {
  EXPECT_TRUE(ValidateTransitionBatch(SampleTransitionBatch("w", 1, 64), kLimits).ok);
}

TEST(TransitionsTest, UnknownSchemaVersionIsRejected) {
  auto b = SampleTransitionBatch("w", 1, 8);
  b.set_schema_version(0);
  ExpectRejected(b, RejectReason::kBadSchemaVersion, "schema_version 0, expected 1");
  b.set_schema_version(kSchemaVersion + 1);
  ExpectRejected(b, RejectReason::kBadSchemaVersion, "schema_version 2");
}

TEST(TransitionsTest, MissingWorkerIdIsRejected) {
  auto b = SampleTransitionBatch("w", 1, 8);
  b.clear_worker_id();
  ExpectRejected(b, RejectReason::kBadShape, "no worker_id");
}

TEST(TransitionsTest, OversizedDimsAndCountsAreRejected) {
  const auto good = SampleTransitionBatch("w", 1, 8);
  auto b = good;
  b.set_obs_dim(kLimits.max_obs_dim + 1);
  ExpectRejected(b, RejectReason::kBadShape, "out of range");
  b = good;
  b.set_action_dim(kLimits.max_action_dim + 1);
  ExpectRejected(b, RejectReason::kBadShape, "out of range");
  b = good;
  b.set_count(kLimits.max_batch_count + 1);
  ExpectRejected(b, RejectReason::kBadShape, "out of range");
  b = good;
  b.set_obs_dim(0);
  ExpectRejected(b, RejectReason::kBadShape, "dims obs 0");
}

TEST(TransitionsTest, ArraysOfTheWrongWidthAreRejected) {
  const auto good = SampleTransitionBatch("w", 1, 8);
  auto b = good;
  b.set_count(9);
  ExpectRejected(b, RejectReason::kBadShape, "obs has 96 values, expected 108");
  b = good;
  b.mutable_action()->RemoveLast();
  ExpectRejected(b, RejectReason::kBadShape, "action has 23 values, expected 24");
  b = good;
  b.mutable_terminal()->pop_back();
  ExpectRejected(b, RejectReason::kBadShape, "terminal has 7 values, expected 8");
  b = good;
  b.mutable_goal()->RemoveLast();
  ExpectRejected(b, RejectReason::kBadShape, "goal has 23 values, expected 24");
}

TEST(TransitionsTest, OptionalArraysMayBeAbsent) {
  auto b = SampleTransitionBatch("w", 1, 8);
  b.clear_goal();
  b.clear_episode_id();
  b.clear_step();
  b.clear_horizon();
  EXPECT_TRUE(ValidateTransitionBatch(b, kLimits).ok);
}

TEST(TransitionsTest, BadHorizonIsRejected) {
  auto b = SampleTransitionBatch("w", 1, 8);
  b.mutable_horizon()->assign(8, '\3');
  EXPECT_TRUE(ValidateTransitionBatch(b, kLimits).ok);
  (*b.mutable_horizon())[5] = '\0';
  ExpectRejected(b, RejectReason::kOutOfBounds, "horizon byte 0 (must be 1..255)");
  b.mutable_horizon()->pop_back();
  ExpectRejected(b, RejectReason::kBadShape, "horizon has 7 values, expected 8");
}

TEST(TransitionsTest, NonFiniteValuesAreRejected) {
  const auto good = SampleTransitionBatch("w", 1, 8);
  auto b = good;
  b.set_next_obs(3, std::numeric_limits<float>::infinity());
  ExpectRejected(b, RejectReason::kNonFinite, "non-finite");
  b = good;
  b.set_goal(0, std::nanf(""));
  ExpectRejected(b, RejectReason::kNonFinite, "non-finite");
  b = good;
  b.set_reward(1, std::nanf(""));
  ExpectRejected(b, RejectReason::kNonFinite, "non-finite");
}

TEST(TransitionsTest, OutOfBoundsActionsRewardsAndFlagsAreRejected) {
  const auto good = SampleTransitionBatch("w", 1, 8);
  auto b = good;
  b.set_action(2, -1.01f);
  ExpectRejected(b, RejectReason::kOutOfBounds, "outside [-1, 1]");
  Limits tight;
  tight.reward_min = -0.5f;
  b = good;
  b.set_reward(0, -0.75f);
  ExpectRejected(b, RejectReason::kOutOfBounds, "reward -0.750000 outside limits", tight);
  b = good;
  (*b.mutable_truncated())[0] = 2;
  ExpectRejected(b, RejectReason::kOutOfBounds, "flag byte not 0/1");
}

// A hostile or broken worker's teacher actions: the wrong count, outside the action
// range or non-finite. The actor loss pulls towards them, so they are checked like
// the actions themselves.
TEST(TransitionsTest, TeacherActionsOfTheWrongCountOutOfRangeOrNonFiniteAreRejected) {
  auto good = SampleTransitionBatch("w", 1, 4);
  for (int i = 0; i < 4 * static_cast<int>(good.action_dim()); ++i) good.add_teacher_action(0.5f);
  EXPECT_TRUE(ValidateTransitionBatch(good, kLimits).ok);
  auto b = good;
  b.add_teacher_action(0.0f);
  ExpectRejected(b, RejectReason::kBadShape, "teacher_action");
  b = good;
  b.set_teacher_action(2, 1.5f);
  ExpectRejected(b, RejectReason::kOutOfBounds, "teacher action 1.5");
  b = good;
  b.set_teacher_action(0, std::numeric_limits<float>::quiet_NaN());
  ExpectRejected(b, RejectReason::kNonFinite, "non-finite");
  b = good;
  b.set_teacher_action(1, -std::numeric_limits<float>::infinity());
  ExpectRejected(b, RejectReason::kNonFinite, "non-finite");
}

}  // namespace
}  // namespace softarm::wire

#include "libs/eval/ranking.h"

namespace softarm::eval {

int GoalTier(const proto::EvaluationReport& r) {
  if (MeetsPrecisionGoal(r.position_success_rate(), r.steady_state_max_mm(), r.tracking_max_mm())) {
    return 2;
  }
  return r.meets_paper_bars() ? 1 : 0;
}

bool Outranks(const proto::EvaluationReport& a, const proto::EvaluationReport& b) {
  const int ta = GoalTier(a), tb = GoalTier(b);
  return ta != tb ? ta > tb : a.score() > b.score();
}

}  // namespace softarm::eval

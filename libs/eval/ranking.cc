#include "libs/eval/ranking.h"

namespace softarm::eval {

int GoalTier(double position_success_rate, double steady_state_p95_mm, double steady_state_max_mm,
             double tracking_max_mm, bool meets_paper_bars) {
  if (MeetsPrecisionGoal(position_success_rate, steady_state_p95_mm, steady_state_max_mm,
                         tracking_max_mm)) {
    return 2;
  }
  return meets_paper_bars ? 1 : 0;
}

int GoalTier(const EvalReport& r) {
  return GoalTier(r.position_success_rate, r.steady_state_p95_mm, r.steady_state_max_mm,
                  r.tracking_max_mm, r.meets_paper_bars);
}

bool Outranks(const EvalReport& a, const EvalReport& b) {
  const int ta = GoalTier(a), tb = GoalTier(b);
  return ta != tb ? ta > tb : a.score > b.score;
}

int GoalTier(const proto::EvaluationReport& r) {
  return GoalTier(r.position_success_rate(), r.steady_state_p95_mm(), r.steady_state_max_mm(),
                  r.tracking_max_mm(), r.meets_paper_bars());
}

bool Outranks(const proto::EvaluationReport& a, const proto::EvaluationReport& b) {
  const int ta = GoalTier(a), tb = GoalTier(b);
  return ta != tb ? ta > tb : a.score() > b.score();
}

}  // namespace softarm::eval

// How "the best policy" is chosen, by every keeper of one (trainer, evaluator, monitors),
// on the in-process EvalReport and on the evaluation report message
// (proto/evaluation.proto) alike; the conversion of an EvalReport into that message is
// libs/eval/reports_codec.h.
//
// Contract: pure functions of the reports; never block, never fail. A report that meets
// a stricter goal outranks one that does not (the precision goal, tier 2, then the
// paper's bars, tier 1), and the score decides among equals. The score alone would trade
// a tracking spike (which fails the bars) for a slightly lower mean error. Both report
// forms rank through the same GoalTier(), so a report and its ToProto() rank alike.
#ifndef SOFTARM_LIBS_EVAL_RANKING_H_
#define SOFTARM_LIBS_EVAL_RANKING_H_

#include "libs/eval/evaluation.h"
#include "proto/evaluation.pb.h"

namespace softarm::eval {

// 2: meets the precision goal, 1: meets the paper's bars, 0: neither.
int GoalTier(double position_success_rate, double steady_state_p95_mm, double steady_state_max_mm,
             double tracking_max_mm, bool meets_paper_bars);

int GoalTier(const EvalReport& report);
bool Outranks(const EvalReport& a, const EvalReport& b);

int GoalTier(const proto::EvaluationReport& report);
bool Outranks(const proto::EvaluationReport& a, const proto::EvaluationReport& b);

}  // namespace softarm::eval

#endif  // SOFTARM_LIBS_EVAL_RANKING_H_

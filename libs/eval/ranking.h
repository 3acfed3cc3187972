// How "the best policy" is chosen among evaluation reports (proto/evaluation.proto); the
// conversion of an EvalReport into that message is libs/wire/reports_codec.h.
//
// Contract: pure functions of the reports; never block, never fail. A report that meets
// a stricter goal outranks one that does not (the precision goal, then the paper's
// bars), and the score decides among equals. The score alone would trade a tracking
// spike (which fails the bars) for a slightly lower mean error.
#ifndef SOFTARM_LIBS_EVAL_RANKING_H_
#define SOFTARM_LIBS_EVAL_RANKING_H_

#include "libs/eval/evaluation.h"
#include "proto/evaluation.pb.h"

namespace softarm::eval {

// 2: meets the precision goal, 1: meets the paper's bars, 0: neither.
int GoalTier(const proto::EvaluationReport& report);
bool Outranks(const proto::EvaluationReport& a, const proto::EvaluationReport& b);

}  // namespace softarm::eval

#endif  // SOFTARM_LIBS_EVAL_RANKING_H_

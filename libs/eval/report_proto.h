// EvalReport (libs/eval) to and from the wire's EvaluationReport (proto/evaluation.proto).
// Contract: pure conversion; traces are not carried over the wire. Also the ranking of
// reports that every keeper of "the best policy" uses.
#ifndef SOFTARM_LIBS_EVAL_REPORT_PROTO_H_
#define SOFTARM_LIBS_EVAL_REPORT_PROTO_H_

#include "libs/eval/evaluation.h"
#include "proto/evaluation.pb.h"

namespace softarm::eval {

proto::EvaluationReport ToProto(const EvalReport& report);

// How "the best policy" is chosen: a report that meets a stricter goal outranks one that
// does not (the precision goal, then the paper's bars), and the score decides among
// equals. The score alone would trade a tracking spike (which fails the bars) for a
// slightly lower mean error.
int GoalTier(const proto::EvaluationReport& report);
bool Outranks(const proto::EvaluationReport& a, const proto::EvaluationReport& b);

}  // namespace softarm::eval

#endif  // SOFTARM_LIBS_EVAL_REPORT_PROTO_H_

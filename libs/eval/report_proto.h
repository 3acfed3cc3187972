// EvalReport (libs/eval) to and from the wire's EvaluationReport (proto/evaluation.proto).
// Contract: pure conversion; traces are not carried over the wire. Also the ranking of
// reports that every keeper of "the best policy" uses.
#ifndef SOFTARM_LIBS_EVAL_REPORT_PROTO_H_
#define SOFTARM_LIBS_EVAL_REPORT_PROTO_H_

#include "libs/eval/evaluation.h"
#include "proto/evaluation.pb.h"

namespace softarm::eval {

proto::EvaluationReport ToProto(const EvalReport& report);

// The ranking of libs/eval/evaluation.h's GoalTier()/Outranks(), on the wire report.
int GoalTier(const proto::EvaluationReport& report);
bool Outranks(const proto::EvaluationReport& a, const proto::EvaluationReport& b);

}  // namespace softarm::eval

#endif  // SOFTARM_LIBS_EVAL_REPORT_PROTO_H_

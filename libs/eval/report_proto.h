// EvalReport (libs/eval) to and from the wire's EvaluationReport (proto/evaluation.proto).
// Contract: pure conversion; traces are not carried over the wire.
#ifndef SOFTARM_LIBS_EVAL_REPORT_PROTO_H_
#define SOFTARM_LIBS_EVAL_REPORT_PROTO_H_

#include "libs/eval/evaluation.h"
#include "proto/evaluation.pb.h"

namespace softarm::eval {

proto::EvaluationReport ToProto(const EvalReport& report);

}  // namespace softarm::eval

#endif  // SOFTARM_LIBS_EVAL_REPORT_PROTO_H_

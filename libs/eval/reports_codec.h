// EvalReport (libs/eval/evaluation.h) to the evaluation report message
// (proto/evaluation.proto); what a report must look like is libs/wire/reports.h.
//
// Contract: pure conversion that stamps wire::kSchemaVersion; traces are not carried
// over the wire. Never blocks, never fails.
#ifndef SOFTARM_LIBS_EVAL_REPORTS_CODEC_H_
#define SOFTARM_LIBS_EVAL_REPORTS_CODEC_H_

#include "libs/eval/evaluation.h"
#include "proto/evaluation.pb.h"

namespace softarm::eval {

proto::EvaluationReport ToProto(const EvalReport& report);

}  // namespace softarm::eval

#endif  // SOFTARM_LIBS_EVAL_REPORTS_CODEC_H_

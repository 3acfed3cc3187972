// The evaluation report (proto/evaluation.proto): what an EvaluationReport must look
// like. Conversion from eval::EvalReport is libs/eval/reports_codec.h.
//
// Contract: ValidateEvaluationReport() is pure and never throws (except
// std::bad_alloc): schema_version, finite score and success_rate, success_rate in
// [0, 1], known task kinds, finite per-task errors and returns.
#ifndef SOFTARM_LIBS_WIRE_REPORTS_H_
#define SOFTARM_LIBS_WIRE_REPORTS_H_

#include "libs/wire/limits.h"
#include "libs/wire/verdict.h"
#include "proto/evaluation.pb.h"

namespace softarm::wire {

Verdict ValidateEvaluationReport(const proto::EvaluationReport& report, const Limits& limits);

}  // namespace softarm::wire

#endif  // SOFTARM_LIBS_WIRE_REPORTS_H_

// eval::EvalReport (libs/eval) to the evaluation report message
// (proto/evaluation.proto); what a report must look like is reports.h.
//
// Contract: pure conversion that stamps kSchemaVersion; traces are not carried over the
// wire. Never blocks, never fails.
#ifndef SOFTARM_LIBS_WIRE_REPORTS_CODEC_H_
#define SOFTARM_LIBS_WIRE_REPORTS_CODEC_H_

#include "libs/eval/evaluation.h"
#include "proto/evaluation.pb.h"

namespace softarm::wire {

proto::EvaluationReport ToProto(const eval::EvalReport& report);

}  // namespace softarm::wire

#endif  // SOFTARM_LIBS_WIRE_REPORTS_CODEC_H_

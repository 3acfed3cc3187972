// The metrics message (proto/metrics.proto): what a Metrics snapshot must look like.
//
// Contract: ValidateMetrics() is pure and never throws (except std::bad_alloc):
// schema_version, a source, named counters and gauges, finite gauge values.
#ifndef SOFTARM_LIBS_WIRE_METRICS_H_
#define SOFTARM_LIBS_WIRE_METRICS_H_

#include "libs/wire/limits.h"
#include "libs/wire/verdict.h"
#include "proto/metrics.pb.h"

namespace softarm::wire {

Verdict ValidateMetrics(const proto::Metrics& metrics, const Limits& limits);

}  // namespace softarm::wire

#endif  // SOFTARM_LIBS_WIRE_METRICS_H_

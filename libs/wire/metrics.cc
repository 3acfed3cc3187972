#include "libs/wire/metrics.h"

#include <cmath>
#include <string>

#include "libs/wire/checks.h"

namespace softarm::wire {

Verdict ValidateMetrics(const proto::Metrics& metrics, const Limits& limits) {
  if (Verdict v = internal::CheckSchema(metrics.schema_version()); !v.ok) return v;
  if (Verdict v = internal::CheckIdentity(metrics.sender(), limits); !v.ok) return v;
  if (metrics.source().empty()) return Verdict::Reject(RejectReason::kBadShape, "no source");
  for (const proto::Counter& c : metrics.counters()) {
    if (c.name().empty()) return Verdict::Reject(RejectReason::kBadShape, "unnamed counter");
  }
  for (const proto::Gauge& g : metrics.gauges()) {
    if (g.name().empty()) return Verdict::Reject(RejectReason::kBadShape, "unnamed gauge");
    if (!std::isfinite(g.value())) {
      return Verdict::Reject(RejectReason::kNonFinite, "gauge " + g.name() + " is non-finite");
    }
  }
  return Verdict::Ok();
}

}  // namespace softarm::wire

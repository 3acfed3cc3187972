#include "libs/wire/reports.h"

#include <cmath>
#include <string>

#include "libs/wire/checks.h"

namespace softarm::wire {

Verdict ValidateEvaluationReport(const proto::EvaluationReport& report, const Limits& limits) {
  if (Verdict v = internal::CheckSchema(report.schema_version()); !v.ok) return v;
  if (Verdict v = internal::CheckIdentity(report.sender(), limits); !v.ok) return v;
  if (!std::isfinite(report.score()) || !std::isfinite(report.success_rate())) {
    return Verdict::Reject(RejectReason::kNonFinite, "non-finite score");
  }
  if (report.success_rate() < 0.0 || report.success_rate() > 1.0) {
    return Verdict::Reject(RejectReason::kOutOfBounds, "success_rate outside [0, 1]");
  }
  for (const proto::TaskResult& task : report.tasks()) {
    if (!proto::TaskKind_IsValid(task.kind())) {
      return Verdict::Reject(RejectReason::kBadShape, "task " + task.task_name() + " kind unknown");
    }
    for (double v : {task.steady_state_error_mm(), task.mean_tracking_error_mm(),
                     task.max_tracking_error_mm(), task.episode_return()}) {
      if (!std::isfinite(v)) {
        return Verdict::Reject(RejectReason::kNonFinite,
                               "task " + task.task_name() + " non-finite");
      }
    }
  }
  return Verdict::Ok();
}

}  // namespace softarm::wire

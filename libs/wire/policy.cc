#include "libs/wire/policy.h"

#include "libs/wire/checks.h"
#include "libs/wire/reports.h"
#include "libs/wire/weights.h"

namespace softarm::wire {

Verdict ValidatePolicyRequest(const proto::PolicyRequest& request, const Limits&) {
  if (Verdict v = internal::CheckSchema(request.schema_version()); !v.ok) return v;
  if (request.client_id().empty() || request.request_id() == 0) {
    return Verdict::Reject(RejectReason::kBadShape, "request without client_id/request_id");
  }
  return Verdict::Ok();
}

Verdict ValidatePolicyReply(const proto::PolicyReply& reply, const Limits& limits) {
  if (Verdict v = internal::CheckSchema(reply.schema_version()); !v.ok) return v;
  if (reply.client_id().empty() || reply.request_id() == 0) {
    return Verdict::Reject(RejectReason::kBadShape, "reply without client_id/request_id");
  }
  if (Verdict v = internal::CheckIdentity(reply.sender(), limits); !v.ok) return v;
  if (reply.found()) {
    if (Verdict v = ValidateActorWeights(reply.policy(), limits); !v.ok) {
      v.detail = "policy: " + v.detail;
      return v;
    }
    if (Verdict v = ValidateEvaluationReport(reply.report(), limits); !v.ok) {
      v.detail = "report: " + v.detail;
      return v;
    }
  }
  return Verdict::Ok();
}

}  // namespace softarm::wire

// The best-policy query (proto/policy.proto): what a PolicyRequest and a PolicyReply
// must look like.
//
// Contract: pure functions, never throw (except std::bad_alloc). Both need
// schema_version, a client_id and a request_id > 0; a reply that says found carries a
// policy passing ValidateActorWeights and a report passing ValidateEvaluationReport (the
// detail then starts with "policy: " or "report: ").
#ifndef SOFTARM_LIBS_WIRE_POLICY_H_
#define SOFTARM_LIBS_WIRE_POLICY_H_

#include "libs/wire/limits.h"
#include "libs/wire/verdict.h"
#include "proto/policy.pb.h"

namespace softarm::wire {

Verdict ValidatePolicyRequest(const proto::PolicyRequest& request, const Limits& limits);
Verdict ValidatePolicyReply(const proto::PolicyReply& reply, const Limits& limits);

}  // namespace softarm::wire

#endif  // SOFTARM_LIBS_WIRE_POLICY_H_

// Who this process (or, in tests, this app) is on the wire: role, name, host, pids, a
// random incarnation id and the start time (proto/identity.proto). Every metrics
// snapshot, report, weights message and policy reply carries one.
//
// Contract: MakeProcessIdentity() reads the host name and the pids and draws 128 random
// bits (std::random_device) for the incarnation; a new one per call, so two apps in one
// test process are two incarnations. Never fails (an unreadable host name is "?").
// Describe() is one line for logs and errors: "learner pid 123 on host (incarnation
// 1a2b3c4d, started 2026-12-15 15:20:01 UTC)".
#ifndef SOFTARM_SERVICES_COMMON_PROCESS_IDENTITY_H_
#define SOFTARM_SERVICES_COMMON_PROCESS_IDENTITY_H_

#include <string>

#include "proto/identity.pb.h"

namespace softarm::services {

proto::ProcessIdentity MakeProcessIdentity(const std::string& role, const std::string& name);
std::string Describe(const proto::ProcessIdentity& id);
// The local host name, as MakeProcessIdentity() records it.
std::string HostName();

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_COMMON_PROCESS_IDENTITY_H_

// What the rig's clients on the command line share (`softarm drive`, `softarm rig`,
// `softarm calibrate --rig`): --run.id is required (a rig belongs to one run; the
// default run id would quietly talk to nobody), and joining the run and finding its rig.
//
// Contract: CheckRunIdGiven() is a pure check of the parsed flags and --config file
// (call after ConfigOptions::Load()); kBadInput naming --run.id. OpenRig() creates the
// participant (transport errors: kUnavailable) and a RigClient named `name`, and waits
// up to `timeout` for the rig (kUnavailable naming the run). Nothing here prints.
#ifndef SOFTARM_SERVICES_CLI_RIG_SESSION_H_
#define SOFTARM_SERVICES_CLI_RIG_SESSION_H_

#include <chrono>
#include <memory>
#include <string>

#include "libs/transport/transport.h"
#include "libs/util/result.h"
#include "services/common/command_line.h"
#include "services/common/rig_client.h"
#include "services/common/run_config.h"

namespace softarm::cli {

util::Status CheckRunIdGiven(const services::ConfigOptions& options);

struct RigSession {
  std::unique_ptr<transport::Participant> participant;
  std::unique_ptr<services::RigClient> client;
};

util::Result<RigSession> OpenRig(const services::RunConfig& config, const std::string& name,
                                 std::chrono::milliseconds timeout);

// The rig's answer timeout of a command's --timeout seconds.
inline std::chrono::milliseconds TimeoutOf(double seconds) {
  return std::chrono::milliseconds(static_cast<long long>(seconds * 1000));
}

}  // namespace softarm::cli

#endif  // SOFTARM_SERVICES_CLI_RIG_SESSION_H_

#include "services/cli/rig_session.h"

#include <utility>

namespace softarm::cli {

util::Status CheckRunIdGiven(const services::ConfigOptions& options) {
  if (options.Sets("run.id")) return util::OkStatus();
  return util::BadInput("--run.id RUN is required: the run whose softarm-rig to talk to");
}

util::Result<RigSession> OpenRig(const services::RunConfig& config, const std::string& name,
                                 std::chrono::milliseconds timeout) {
  RigSession session;
  try {
    session.participant = transport::CreateParticipant(config.Transport("operator"));
  } catch (const transport::TransportError& e) {
    return util::Unavailable(std::string("transport: ") + e.what());
  }
  session.client = std::make_unique<services::RigClient>(*session.participant, name);
  if (util::Status found = session.client->WaitForRig(timeout); !found.ok()) {
    return std::move(found).error().WithContext("run '" + config.run_id + "'");
  }
  return session;
}

}  // namespace softarm::cli

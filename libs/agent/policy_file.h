// Reading and writing PolicyFile (proto/policy_file.proto): a trained actor together with
// the environment settings that give its inputs and outputs their meaning.
//
// Contract: SavePolicyFile() writes atomically (util::WriteFileAtomically). LoadPolicyFile()
// validates everything (format version, network shapes and finiteness via
// nn::MlpFromProto, 9 inputs and 6 outputs, environment settings) and returns nullopt
// with `error` set otherwise; a damaged file is never half-loaded. MakePolicyFile() is the
// one place that assembles a PolicyFile (the evaluator's best policy, `softarm pull`,
// `softarm train-local --out`), so every writer fills the same fields the same way.
#ifndef SOFTARM_LIBS_AGENT_POLICY_FILE_H_
#define SOFTARM_LIBS_AGENT_POLICY_FILE_H_

#include <cstdint>
#include <optional>
#include <string>

#include "libs/env/env_settings.h"
#include "libs/nn/mlp.h"
#include "proto/policy_file.pb.h"

namespace softarm::agent {

inline constexpr unsigned kPolicyFileFormatVersion = 1;

struct LoadedPolicy {
  nn::Mlp actor;
  // The training environment with the file's arm, scaling and threshold applied.
  env::EnvSettings env;
  proto::PolicyFile file;  // everything else (versions, report, run id)
};

proto::PolicyEnvironment ToProto(const env::EnvSettings& env);
// Applies a PolicyEnvironment onto `base`; the result must still pass Validate().
env::EnvSettings FromProto(const proto::PolicyEnvironment& proto, env::EnvSettings base = {});

// Where a policy came from; fields left at their defaults stay unset in the file.
struct PolicyOrigin {
  std::uint64_t policy_version = 0;  // ActorWeights.version in its run
  std::uint64_t updates = 0;
  std::optional<proto::EvaluationReport> report;  // the evaluation that ranked it
  std::string run_id;
  std::int64_t saved_time_ns = 0;
};

// A PolicyFile (format kPolicyFileFormatVersion) of `actor` acting in `environment`.
proto::PolicyFile MakePolicyFile(const proto::Network& actor,
                                 const proto::PolicyEnvironment& environment, PolicyOrigin origin);

// Checks a PolicyFile message (as received from the evaluator or read from disk).
std::optional<LoadedPolicy> CheckPolicyFile(const proto::PolicyFile& file, std::string* error);

bool SavePolicyFile(const std::string& path, const proto::PolicyFile& file, std::string* error);
std::optional<LoadedPolicy> LoadPolicyFile(const std::string& path, std::string* error);

}  // namespace softarm::agent

#endif  // SOFTARM_LIBS_AGENT_POLICY_FILE_H_

// Policy files (proto/policy_file.proto): a trained actor together with the environment
// settings that give its inputs and outputs their meaning; written by the evaluator and
// `softarm train-local`/`pull`, read by `play`, `report`, `plot-eval`, `export` and
// `train`. Its own library (softarm::policy, floor 4) because it builds the types of
// two floors below it: nn::Mlp and env::EnvSettings.
//
// Contract
// - MakePolicyFile() is the one place that assembles a PolicyFile (the evaluator's best
//   policy, `softarm pull`, `softarm train-local --out`), so every writer fills the same
//   fields the same way; it validates nothing (CheckPolicyFile() does).
// - On disk a policy file is in the project's one file frame (libs/util/frame.h, the
//   checkpoint's too), so that a flipped bit or a truncation is caught before the
//   message is parsed:
//     bytes 0..7   magic "SAPOLI\r\n"
//     bytes 8..11  uint32 frame version (wire::kPolicyFrameVersion)
//     bytes 12..15 uint32 CRC32 (zlib) of every byte from 16 to the end
//     bytes 16..23 uint64 length of the serialized PolicyFile (exactly the rest)
//   Unframed files (written before the frame) are refused with a message saying so;
//   the order of the checks and their messages are util::Unframe()'s.
// - SavePolicyFile() writes atomically (util::WriteFileAtomically); fails with the
//   write's IoError, or Internal when serialization fails.
// - CheckPolicyFile() is the boundary check of a PolicyFile, whether read from disk or
//   assembled from a PolicyReply: format_version == wire::kPolicyFileFormatVersion, an
//   actor that passes wire::ValidateNetwork() mapping ObservationSize(layout) observations
//   to env::kActionDim actions with at most wire::kMaxPolicyNetworkParams parameters,
//   environment settings present, finite and within wire::kMaxGeometryMm /
//   wire::kMaxErrorScale, and valid. The layout is the file's
//   PolicyEnvironment.observation (empty: the paper's); an unknown block fails. It
//   fails with a BadInput naming the first problem; a damaged file is never
//   half-loaded.
// - LoadPolicyFile() = read (a regular file of at most wire::kMaxPolicyFileBytes) +
//   unframe + parse + CheckPolicyFile(); errors are prefixed with the path (NotFound or
//   IoError from the read, BadInput for the contents). Blocks on the file read only.
// Nothing here throws (except std::bad_alloc).
#ifndef SOFTARM_LIBS_POLICY_POLICY_FILE_H_
#define SOFTARM_LIBS_POLICY_POLICY_FILE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "libs/env/env_settings.h"
#include "libs/nn/mlp.h"
#include "libs/util/frame.h"
#include "libs/util/result.h"
#include "libs/wire/limits.h"  // wire::kPolicyFileFormatVersion, for writers of PolicyFile
#include "proto/policy_file.pb.h"

namespace softarm::policy {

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

// A PolicyFile (format wire::kPolicyFileFormatVersion) of `actor` acting in `environment`.
proto::PolicyFile MakePolicyFile(const proto::Network& actor,
                                 const proto::PolicyEnvironment& environment, PolicyOrigin origin);

util::Result<LoadedPolicy> CheckPolicyFile(const proto::PolicyFile& file);

inline constexpr std::size_t kPolicyFrameHeaderBytes = util::kFrameHeaderBytes;
// The file image of a serialized PolicyFile, and back (views into `contents`).
std::string FramePolicyFile(std::string_view message);
util::Result<std::string_view> UnframePolicyFile(std::string_view contents);

util::Status SavePolicyFile(const std::string& path, const proto::PolicyFile& file);
util::Result<LoadedPolicy> LoadPolicyFile(const std::string& path);

}  // namespace softarm::policy

#endif  // SOFTARM_LIBS_POLICY_POLICY_FILE_H_

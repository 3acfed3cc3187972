// Every version and every limit of the messages (proto/) and files the system exchanges:
// the one place to look up, or bump, what a reader accepts.
//
// Contract: constants and a plain struct only; nothing here blocks or fails. Writers
// stamp these versions and the readers of libs/wire refuse any other, so a bump here is
// a deliberate format change; the evolution rule atop each proto/*.proto says when one
// is due.
#ifndef SOFTARM_LIBS_WIRE_LIMITS_H_
#define SOFTARM_LIBS_WIRE_LIMITS_H_

#include <cstdint>

namespace softarm::wire {

// schema_version of every DDS message of proto/ (TransitionBatch, ActorWeights, Metrics,
// EvaluationReport, PolicyRequest, PolicyReply).
inline constexpr std::uint32_t kSchemaVersion = 1;
// proto::Network::format_version (actors and critics on the wire, in policy files and
// in checkpoints).
inline constexpr std::uint32_t kNetworkFormatVersion = 1;
// A zero-anchored network (proto::Network.anchor_keep); plain networks stay version 1 so
// that older readers keep reading them.
inline constexpr std::uint32_t kAnchoredNetworkFormatVersion = 2;
// proto::PolicyFile::format_version (best_policy.pb, `softarm pull` output).
inline constexpr std::uint32_t kPolicyFileFormatVersion = 1;
// The frame around a policy file (libs/policy/policy_file.h, libs/util/frame.h): magic,
// this version, length, CRC32.
inline constexpr std::uint32_t kPolicyFrameVersion = 1;
// Checkpoint files: the frame's version (libs/util/frame.h) and
// proto::Checkpoint::format_version (libs/rl/checkpoint.h).
inline constexpr std::uint32_t kCheckpointFormatVersion = 1;

// Bounds on the content of received messages and loaded files; the defaults are what
// every reader applies unless a transport is configured otherwise
// (transport::TransportSettings::limits). They protect readers from absurd allocations
// driven by a corrupt header, not from merely unusual values.
struct Limits {
  // Rewards outside [reward_min, reward_max] are rejected as out of bounds; the default
  // is generous because the reward scale belongs to libs/env.
  float reward_min = -1.0e6f;
  float reward_max = 1.0e6f;
  // Largest accepted observation / action width and transitions per batch.
  std::uint32_t max_obs_dim = 4096;
  std::uint32_t max_action_dim = 256;
  std::uint32_t max_batch_count = 1u << 20;
  // Largest accepted network: layers, and units per layer (input_size included).
  std::uint32_t max_layers = 64;
  std::uint32_t max_layer_width = 1u << 16;
  // One ack per worker in ActorWeights; far more than any run has workers means a
  // malformed message. Worker ids are at most this long.
  std::uint32_t max_acks = 4096;
  std::uint32_t max_worker_id_bytes = 256;
  // Each text field of a ProcessIdentity (role, name, host, incarnation).
  std::uint32_t max_identity_field_bytes = 256;
};

// Files: what a reader accepts before it parses anything.
// Policy files: the default actor is ~0.3 MB, the paper's ~2 MB; 256 MiB is an actor of
// ~64M parameters, far past anything the learner can train here.
inline constexpr std::uint64_t kMaxPolicyFileBytes = std::uint64_t{256} << 20;
// Parameters of one network in a policy file.
inline constexpr std::uint64_t kMaxPolicyNetworkParams = std::uint64_t{64} << 20;
// Arm geometry and scales in a policy file (mm, 1/mm): finite, positive, at most this.
// A 10 m chamber is a different machine, not a policy of this one.
inline constexpr double kMaxGeometryMm = 10'000.0;
inline constexpr double kMaxErrorScale = 1'000.0;
// Trajectory CSV files (`play --trajectory-file`); configuration files have theirs in
// libs/config/loader.h.
inline constexpr std::uint64_t kMaxTrajectoryFileBytes = std::uint64_t{64} << 20;
// Checkpoints: replay rings larger than this many transitions are refused on load
// (a crafted size near 2^63 would overflow every offset computed from it).
inline constexpr std::uint64_t kMaxReplayCapacity = std::uint64_t{1} << 40;

}  // namespace softarm::wire

#endif  // SOFTARM_LIBS_WIRE_LIMITS_H_

#include "libs/rl/learner.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <utility>

#include "libs/nn/network_codec.h"
#include "libs/rl/algorithm_registry.h"
#include "libs/rl/checkpoint.h"
#include "libs/util/atomic_file.h"
#include "libs/wire/limits.h"
#include "proto/checkpoint.pb.h"

namespace softarm::rl {
namespace {

LearnerSettings Prepare(LearnerSettings s) {
  if (std::string error = Validate(s); !error.empty()) {
    throw std::invalid_argument("learner settings: " + error);
  }
  s.replay = LearnerReplaySettings(s);
  if (s.fit_replay_to_memory) {
    if (std::optional<std::uint64_t> available = MemAvailableBytes()) {
      const std::int64_t fitting = LargestFittingCapacity(s.replay, *available);
      if (fitting < s.replay.capacity) {
        spdlog::warn(
            "replay: capacity {} does not fit in {:.3g}% of MemAvailable ({:.2f} GiB); "
            "using {}",
            s.replay.capacity, 100.0 * s.replay.max_memory_fraction,
            static_cast<double>(*available) / (1 << 30), fitting);
        s.replay.capacity = std::max<std::int64_t>(fitting, 1);
      }
    }
  }
  return s;
}

// The value of `key=` in key=value lines, or nullopt.
std::optional<std::string_view> TextValue(std::string_view text, std::string_view key) {
  std::size_t at = 0;
  while (at < text.size()) {
    std::size_t end = text.find('\n', at);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(at, end - at);
    if (line.size() > key.size() && line.substr(0, key.size()) == key && line[key.size()] == '=') {
      return line.substr(key.size() + 1);
    }
    at = end + 1;
  }
  return std::nullopt;
}

}  // namespace

std::string ImpliedAlgorithm(std::string_view settings_text) {
  const std::optional<std::string_view> twin = TextValue(settings_text, "twin_critics");
  const std::optional<std::string_view> noise = TextValue(settings_text, "target_noise_std");
  const std::optional<std::string_view> delay = TextValue(settings_text, "actor_delay");
  if (!twin && !noise && !delay) return {};
  // ToText() writes bools as 0/1 and floats in the stream's shortest form ("0").
  const bool td3 = (twin && *twin != "0") || (noise && *noise != "0") || (delay && *delay != "1");
  return td3 ? "td3" : "ddpg";
}

Learner::Learner(const LearnerSettings& settings) : settings_(Prepare(settings)) {
  const LearnerSettings& s = settings_;
  spdlog::info("replay: capacity {} x {} bytes = {:.3f} GiB{}", s.replay.capacity,
               ReplayBytesPerTransition(s.replay),
               static_cast<double>(ReplayBytesNeeded(s.replay)) / (1 << 30),
               s.replay.prioritized ? " (prioritized)" : "");
  replay_ = std::make_unique<ReplayBuffer>(s.replay, DeriveSeed(s.seed, kReplaySeedStream));
  algorithm_ = MakeAlgorithm(s);
  spdlog::info("learner: algorithm {}", algorithm_->name());
}

Learner::~Learner() = default;

Batch Learner::MakeBatch() const {
  return Batch(settings_.batch_size, settings_.obs_dim, settings_.action_dim);
}

bool Learner::Sample(Batch* batch) { return replay_->Sample(settings_.batch_size, batch); }

bool Learner::Step(Batch* batch) {
  if (!Sample(batch)) return false;
  const UpdateStats& stats = Update(*batch);
  if (!stats.skipped) {
    replay_->UpdatePriorities(
        std::span<const std::int64_t>(batch->index.data(), static_cast<std::size_t>(batch->size)),
        td_errors());
  }
  return true;
}

proto::Network Learner::ActorProto() const { return nn::MlpToProto(actor()); }

util::Status Learner::SaveCheckpoint(const std::string& path,
                                     std::span<const OuNoise* const> exploration) const {
  proto::Checkpoint checkpoint;
  checkpoint.set_format_version(wire::kCheckpointFormatVersion);
  proto::LearnerState* state = checkpoint.mutable_learner();
  state->set_obs_dim(static_cast<std::uint32_t>(settings_.obs_dim));
  state->set_action_dim(static_cast<std::uint32_t>(settings_.action_dim));
  state->set_algorithm(std::string(algorithm_->name()));
  algorithm_->SaveState(state);
  state->set_settings_text(ToText(settings_));
  replay_->SaveState(checkpoint.mutable_replay());
  for (const OuNoise* noise : exploration) noise->SaveState(checkpoint.add_exploration());
  std::string message;
  if (!checkpoint.SerializeToString(&message)) {
    return util::Internal("checkpoint message does not serialize (over protobuf's 2 GiB limit?)");
  }
  const std::string file = FrameCheckpoint(message, replay_->RawBytes(),
                                           [this](std::string* out) { replay_->AppendRaw(out); });
  return util::WriteFileAtomically(path, file);
}

util::Status Learner::LoadCheckpoint(const std::string& path,
                                     std::span<OuNoise* const> exploration) {
  // A checkpoint larger than the memory there is cannot be loaded anyway; refusing it
  // up front keeps a crafted or foreign file from exhausting memory.
  const std::uint64_t cap = MemAvailableBytes().value_or(std::uint64_t{1} << 40);
  SOFTARM_ASSIGN_OR_RETURN(const std::string contents, util::ReadFile(path, cap));
  SOFTARM_ASSIGN_OR_RETURN(const util::Unframed unframed, UnframeCheckpoint(contents));
  const std::string_view message = unframed.message, raw = unframed.trailer;
  proto::Checkpoint checkpoint;
  if (!checkpoint.ParseFromArray(message.data(), static_cast<int>(message.size()))) {
    return util::BadInput("checkpoint message does not parse");
  }
  if (checkpoint.format_version() != wire::kCheckpointFormatVersion) {
    return util::BadInput("checkpoint message format_version " +
                          std::to_string(checkpoint.format_version()) + " is not known");
  }
  const proto::LearnerState& state = checkpoint.learner();
  if (state.obs_dim() != static_cast<std::uint32_t>(settings_.obs_dim) ||
      state.action_dim() != static_cast<std::uint32_t>(settings_.action_dim)) {
    return util::BadInput("checkpoint obs/action dims differ from the learner's");
  }
  // Checkpoints from before the algorithm was recorded: the writer's settings tell.
  std::string written_by = state.algorithm();
  const bool implied = written_by.empty();
  if (implied) written_by = ImpliedAlgorithm(state.settings_text());
  if (!written_by.empty() && written_by != algorithm_->name()) {
    return util::BadInput("checkpoint was written by algorithm " + written_by +
                          (implied ? " (implied by its settings)" : "") + ", this learner runs " +
                          std::string(algorithm_->name()) + " (set the learner's algorithm to " +
                          written_by + " to resume it)");
  }
  // Same parameter count, other function: an anchored actor's weights mean something
  // else in a plain one (checkpoints without the line were written by plain actors).
  const std::optional<std::string_view> anchor = TextValue(state.settings_text(), "actor_anchor");
  if ((anchor && *anchor != "0") != settings_.actor_anchor) {
    return util::BadInput(
        std::string("checkpoint was written by a ") +
        (settings_.actor_anchor ? "plain" : "zero-anchored") + " actor, this learner's is " +
        (settings_.actor_anchor ? "zero-anchored" : "plain") + " (learner.actor_anchor)");
  }
  if (checkpoint.exploration_size() != static_cast<int>(exploration.size())) {
    return util::BadInput("checkpoint has " + std::to_string(checkpoint.exploration_size()) +
                          " exploration states, caller passed " +
                          std::to_string(exploration.size()));
  }
  // Everything that can fail is checked before anything changes: the replay and the
  // exploration states first, then the algorithm, whose LoadState() is all-or-nothing.
  SOFTARM_RETURN_IF_ERROR(replay_->CheckState(checkpoint.replay(), raw));
  // OU states validate and apply one by one; check them all on copies first.
  for (std::size_t i = 0; i < exploration.size(); ++i) {
    OuNoise probe = *exploration[i];
    SOFTARM_RETURN_IF_ERROR(probe.LoadState(checkpoint.exploration(static_cast<int>(i))));
  }
  SOFTARM_RETURN_IF_ERROR(algorithm_->LoadState(state));

  replay_->ApplyState(checkpoint.replay(), raw);
  for (std::size_t i = 0; i < exploration.size(); ++i) {
    // Checked on a copy above; cannot fail here.
    (void)exploration[i]->LoadState(checkpoint.exploration(static_cast<int>(i)));
  }
  return util::OkStatus();
}

}  // namespace softarm::rl

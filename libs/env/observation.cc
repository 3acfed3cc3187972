#include "libs/env/observation.h"

#include <cmath>
#include <stdexcept>

#include "libs/config/keys.h"

namespace softarm::env {
namespace {

constexpr ObsBlock kAll[] = {
    ObsBlock::kError,          ObsBlock::kPreviousAction,  ObsBlock::kLengths,
    ObsBlock::kTargetVelocity, ObsBlock::kErrorFine,       ObsBlock::kChamberEstimate,
    ObsBlock::kCommandPending, ObsBlock::kHysteresisState, ObsBlock::kCommandDirection};

}  // namespace

int BlockSize(ObsBlock block) {
  switch (block) {
    case ObsBlock::kError:
    case ObsBlock::kTargetVelocity:
    case ObsBlock::kErrorFine:
      return 3;
    case ObsBlock::kPreviousAction:
    case ObsBlock::kLengths:
    case ObsBlock::kChamberEstimate:
    case ObsBlock::kCommandPending:
    case ObsBlock::kHysteresisState:
    case ObsBlock::kCommandDirection:
      return 6;
  }
  return 0;
}

const char* BlockName(ObsBlock block) {
  switch (block) {
    case ObsBlock::kError:
      return "error";
    case ObsBlock::kPreviousAction:
      return "previous_action";
    case ObsBlock::kLengths:
      return "lengths";
    case ObsBlock::kTargetVelocity:
      return "target_velocity";
    case ObsBlock::kErrorFine:
      return "error_fine";
    case ObsBlock::kChamberEstimate:
      return "chamber_estimate";
    case ObsBlock::kCommandPending:
      return "command_pending";
    case ObsBlock::kHysteresisState:
      return "hysteresis_state";
    case ObsBlock::kCommandDirection:
      return "command_direction";
  }
  return "?";
}

int ObservationSize(const ObservationLayout& layout) {
  int size = 0;
  for (ObsBlock b : layout.blocks) size += BlockSize(b);
  return size;
}

int BlockOffset(const ObservationLayout& layout, ObsBlock block) {
  int offset = 0;
  for (ObsBlock b : layout.blocks) {
    if (b == block) return offset;
    offset += BlockSize(b);
  }
  return -1;
}

bool IsPaperLayout(const ObservationLayout& layout) {
  return layout.blocks == std::vector<ObsBlock>{ObsBlock::kError, ObsBlock::kPreviousAction};
}

namespace {

// Writes `block` at `out` and returns the end: the one encoding of every block.
float* WriteBlock(const ObservationLayout& layout, ObsBlock block, const ObservationInputs& in,
                  float* out) {
  switch (block) {
    case ObsBlock::kError:
      for (int k = 0; k < 3; ++k) *out++ = static_cast<float>(in.error_mm[k] * layout.error_scale);
      break;
    case ObsBlock::kPreviousAction:
      for (int k = 0; k < 6; ++k) *out++ = in.previous_action[k];
      break;
    case ObsBlock::kLengths: {
      const double span = in.max_length_mm - in.min_length_mm;
      for (int k = 0; k < 6; ++k) {
        *out++ = static_cast<float>(2.0 * (in.lengths_mm[k] - in.min_length_mm) / span - 1.0);
      }
      break;
    }
    case ObsBlock::kTargetVelocity:
      for (int k = 0; k < 3; ++k) {
        *out++ = static_cast<float>(in.target_velocity[k] * layout.velocity_scale);
      }
      break;
    case ObsBlock::kErrorFine:
      for (int k = 0; k < 3; ++k) {
        *out++ = static_cast<float>(std::tanh(in.error_mm[k] / layout.error_fine_mm));
      }
      break;
    case ObsBlock::kChamberEstimate: {
      const double* l = in.estimate_mm != nullptr ? in.estimate_mm : in.lengths_mm;
      const double span = in.max_length_mm - in.min_length_mm;
      for (int k = 0; k < 6; ++k) {
        *out++ = static_cast<float>(2.0 * (l[k] - in.min_length_mm) / span - 1.0);
      }
      break;
    }
    case ObsBlock::kCommandPending:
      for (int k = 0; k < 6; ++k) {
        *out++ = in.pending_mm != nullptr
                     ? static_cast<float>(std::tanh(in.pending_mm[k] / kPendingScaleMm))
                     : 0.0f;
      }
      break;
    case ObsBlock::kHysteresisState:
      for (int k = 0; k < 6; ++k) {
        *out++ = in.hysteresis_state != nullptr ? static_cast<float>(in.hysteresis_state[k]) : 0.0f;
      }
      break;
    case ObsBlock::kCommandDirection:
      for (int k = 0; k < 6; ++k) {
        *out++ = in.direction != nullptr ? static_cast<float>(in.direction[k]) : 0.0f;
      }
      break;
  }
  return out;
}

}  // namespace

void BuildObservation(const ObservationLayout& layout, const ObservationInputs& in, float* out) {
  for (ObsBlock b : layout.blocks) out = WriteBlock(layout, b, in, out);
}

void RewriteGoalBlocks(const ObservationLayout& layout, const double* error_mm, float* obs) {
  static constexpr double kStill[3] = {0.0, 0.0, 0.0};
  const ObservationInputs in{error_mm, nullptr, nullptr, kStill, 0.0, 0.0};
  for (ObsBlock b : layout.blocks) {
    if (b == ObsBlock::kError || b == ObsBlock::kErrorFine || b == ObsBlock::kTargetVelocity) {
      WriteBlock(layout, b, in, obs);
    }
    obs += BlockSize(b);
  }
}

std::vector<ObsBlock> ParseObservationBlocks(std::string_view text) {
  std::vector<ObsBlock> blocks;
  for (const std::string& name : config::SplitList(text)) {
    bool found = false;
    for (ObsBlock b : kAll) {
      if (name == BlockName(b)) {
        for (ObsBlock seen : blocks) {
          if (seen == b) throw std::invalid_argument("observation block '" + name + "' repeated");
        }
        blocks.push_back(b);
        found = true;
      }
    }
    if (!found) {
      throw std::invalid_argument(
          "unknown observation block '" + name +
          "' (known: error, previous_action, lengths, target_velocity, error_fine, "
          "chamber_estimate, command_pending, hysteresis_state, command_direction)");
    }
  }
  return blocks;
}

std::string FormatObservationBlocks(const std::vector<ObsBlock>& blocks) {
  std::string out;
  for (ObsBlock b : blocks) {
    if (!out.empty()) out += ',';
    out += BlockName(b);
  }
  return out;
}

std::optional<std::string> ValidateLayout(const ObservationLayout& layout) {
  bool has_error = false;
  for (size_t i = 0; i < layout.blocks.size(); ++i) {
    if (BlockSize(layout.blocks[i]) == 0) return "observation: unknown block";
    has_error = has_error || layout.blocks[i] == ObsBlock::kError;
    for (size_t j = 0; j < i; ++j) {
      if (layout.blocks[j] == layout.blocks[i]) {
        return std::string("observation: block ") + BlockName(layout.blocks[i]) + " repeated";
      }
    }
  }
  if (!has_error) return "observation: the layout must hold the error block";
  if (!(layout.error_scale > 0) || !std::isfinite(layout.error_scale)) {
    return "observation: error_scale must be > 0";
  }
  if (!(layout.velocity_scale > 0) || !std::isfinite(layout.velocity_scale)) {
    return "observation: velocity_scale must be > 0";
  }
  if (!(layout.error_fine_mm > 0) || !std::isfinite(layout.error_fine_mm)) {
    return "observation: error_fine_mm must be > 0";
  }
  return std::nullopt;
}

std::vector<float> AnchorKeep(const ObservationLayout& layout) {
  std::vector<float> keep;
  for (ObsBlock b : layout.blocks) {
    keep.insert(keep.end(), static_cast<std::size_t>(BlockSize(b)),
                b == ObsBlock::kLengths || b == ObsBlock::kChamberEstimate ||
                        b == ObsBlock::kHysteresisState || b == ObsBlock::kCommandDirection
                    ? 1.0f
                    : 0.0f);
  }
  return keep;
}

}  // namespace softarm::env

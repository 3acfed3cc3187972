// The observation a policy sees: an ordered list of feature blocks, recorded in every
// policy file (proto/policy_file.proto PolicyEnvironment.observation), and the ONE
// function that builds an observation from it. The environment, `softarm play`, `pull`,
// the evaluator and every exporter read the layout from the policy and build the input
// through BuildObservation(), so a policy is always fed what it was trained on.
//
// Blocks, in the order the layout lists them (sizes add up to ObservationSize()):
//
// | block            | size | value                                                     |
// |------------------|-----:|-----------------------------------------------------------|
// | error            |    3 | (target - tip) x, y, z in mm, times error_scale            |
// | previous_action  |    6 | the last action applied, in [-1, 1] (0 after a reset)      |
// | lengths          |    6 | commanded chamber lengths mapped to [-1, 1]:               |
// |                  |      |   2 (l - arm.min_length_mm) / (max - min) - 1              |
// | target_velocity  |    3 | target(t) - target(t-1), mm per step, times velocity_scale |
// |                  |      |   (0 for a fixed target and right after a reset)           |
// | error_fine       |    3 | tanh((target - tip) / error_fine_mm): the error again, at   |
// |                  |      |   millimetre resolution near the target, bounded far away   |
// | chamber_estimate |    6 | the actuation model's chamber lengths, mapped as lengths    |
// |                  |      |   (equal to lengths with ideal actuation)                   |
// | command_pending  |    6 | tanh((command - lag output) / 5 mm): what the dead time and |
// |                  |      |   the lag have yet to deliver (0 with ideal actuation)      |
// | hysteresis_state |    6 | (hysteresis output - lag output) / the widest play's radius |
// |                  |      |   (half the loop width with one play), in [-1, 1]: where in |
// |                  |      |   its band each chamber sits (0 without hysteresis)         |
// | command_direction|    6 | sign of each chamber's last command change: +1, -1, 0 (0    |
// |                  |      |   before any change and with ideal actuation)               |
//
// The paper's layout (kPaperLayout) is error, previous_action: 9 floats. A policy file
// without a layout means the paper's layout. Open loop, every block is known to the
// controller itself: it commands the lengths and knows the target schedule; the
// actuation blocks come from its own copy of the actuation model, stepped with the
// commands it sent (libs/actuation), so they too need no measurement.
//
// Contract: pure functions, no allocation in BuildObservation(); ParseObservationBlocks()
// throws std::invalid_argument naming the unknown block or the repeated one.
#ifndef SOFTARM_LIBS_ENV_OBSERVATION_H_
#define SOFTARM_LIBS_ENV_OBSERVATION_H_

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace softarm::env {

// Values match proto::ObservationBlock (proto/policy_file.proto); never renumber.
enum class ObsBlock : int {
  kError = 1,
  kPreviousAction = 2,
  kLengths = 3,
  kTargetVelocity = 4,
  kErrorFine = 5,
  kChamberEstimate = 6,
  kCommandPending = 7,
  kHysteresisState = 8,
  kCommandDirection = 9,
};

inline constexpr int kMaxObsDim = 3 + 6 + 6 + 3 + 3 + 4 * 6;
// The scale of the command_pending block, mm.
inline constexpr double kPendingScaleMm = 5.0;

struct ObservationLayout {
  // The blocks in order; each at most once. Must hold kError.
  std::vector<ObsBlock> blocks = {ObsBlock::kError, ObsBlock::kPreviousAction};
  // Position error (mm) is multiplied by this before it enters the observation. 0.05 learned
  // faster and held more precisely than 0.01 in the train-local sweeps (docs/tuning.md).
  double error_scale = 0.05;
  // Target velocity (mm per step) is multiplied by this (3 mm/step -> 1.5).
  double velocity_scale = 0.5;
  // The error_fine block is tanh(error / this): 1 mm -> 0.46 at 2 mm, where error_scale
  // 0.05 gives 0.05, so that the last millimetres stay visible to the networks.
  double error_fine_mm = 2.0;
};

// The inputs of one observation; pointers to 3 or 6 values.
struct ObservationInputs {
  const double* error_mm;         // target - tip, 3
  const float* previous_action;   // 6
  const double* lengths_mm;       // 6
  const double* target_velocity;  // mm per step, 3
  double min_length_mm;
  double max_length_mm;
  // The actuation blocks' inputs (6 each); null for "ideal": the estimate is then
  // lengths_mm and the others 0.
  const double* estimate_mm = nullptr;
  const double* pending_mm = nullptr;
  const double* hysteresis_state = nullptr;
  const double* direction = nullptr;
};

int BlockSize(ObsBlock block);
const char* BlockName(ObsBlock block);
// Floats in an observation of `layout`.
int ObservationSize(const ObservationLayout& layout);
// Offset of `block` in the observation, or -1 when the layout lacks it.
int BlockOffset(const ObservationLayout& layout, ObsBlock block);
bool IsPaperLayout(const ObservationLayout& layout);

// One value per observation row: 1 for the rows that say where the arm is (lengths,
// chamber estimate, hysteresis state, command direction), 0 for those that vanish at
// rest (error, previous action, target velocity, command pending). The
// zero-anchored actor's anchor (nn::Mlp::anchor_keep()) is the observation times this.
std::vector<float> AnchorKeep(const ObservationLayout& layout);

// Writes ObservationSize(layout) floats to `out`.
void BuildObservation(const ObservationLayout& layout, const ObservationInputs& in, float* out);

// Rewrites, in an observation of `layout`, the blocks that depend on the goal for a new
// goal held still (hindsight relabelling): error and error_fine from `error_mm`, the
// target velocity to 0. The other blocks are left as they are.
void RewriteGoalBlocks(const ObservationLayout& layout, const double* error_mm, float* obs);

// "error,previous_action,lengths,target_velocity,error_fine" <-> blocks.
std::vector<ObsBlock> ParseObservationBlocks(std::string_view text);
std::string FormatObservationBlocks(const std::vector<ObsBlock>& blocks);
// The first problem of a layout (no error block, a repeat, bad scales), or nullopt.
std::optional<std::string> ValidateLayout(const ObservationLayout& layout);

}  // namespace softarm::env

#endif  // SOFTARM_LIBS_ENV_OBSERVATION_H_

// The actuation model stepped: six chambers of one arm, each command -> dead time ->
// first-order lag -> rate limit -> Prandtl-Ishlinskii play operators -> static map ->
// chamber length (actuation_params.h). Also the model's inverses a controller needs: the
// static inverse (the quasi-static command for a length) and the one-step predictive
// inverse (the command, within the controller's own limits, whose predicted length after
// the dead time comes closest to a desired length).
//
// Contract: plain values, copyable, no allocation after construction; deterministic.
// Non-finite commands are the caller's to refuse (env and play clip actions before).
// ArmActuator's constructor throws std::invalid_argument (naming the key) when the
// parameters fail Validate() or the static map does not rise over [lo, hi].
#ifndef SOFTARM_LIBS_ACTUATION_ACTUATOR_H_
#define SOFTARM_LIBS_ACTUATION_ACTUATOR_H_

#include <array>

#include "libs/actuation/actuation_params.h"

namespace softarm::actuation {

// One chamber's parameters, derived once from ActuationParams.
struct ChamberModel {
  int history_whole = 0;                           // floor(dead time)
  double history_frac = 0;                         // dead time - floor
  double lag_alpha = 1;                            // 1 - exp(-1 / tau); 1 without lag
  double rate_limit = 0;                           // mm per step, 0: none
  int plays = 0;                                   // play operators (0 without hysteresis)
  std::array<double, kMaxPlayOperators> radius{};  // half-widths, mm
  double reference = 0;                            // the map's r, mm
  double gain = 1, quadratic = 0, cubic = 0;

  // Static map h -> length, and its inverse (Newton, guarded by bisection).
  double Map(double h) const;
  double InverseMap(double length) const;
};

// One chamber's hidden state.
struct ChamberState {
  // Recent commands, newest at `head`: the dead time's pipeline.
  std::array<double, kMaxDeadTimeSteps + 2> history{};
  int head = 0;
  double lag = 0;  // output of the lag (and rate limit), mm
  std::array<double, kMaxPlayOperators> play{};
  double command = 0;    // the last command
  double direction = 0;  // sign of the last command change: +1, -1, 0 before any
  double length = 0;     // the chamber's length now
};

ChamberModel MakeChamberModel(const ActuationParams& params, int chamber, double reference);

// At rest at `command`: the pipeline full of it, the lag settled, the plays centred (the
// loop's middle, no direction). The length is Map(command).
void Rest(const ChamberModel& m, double command, ChamberState& s);
// One control step with `command`; returns the new length.
double Step(const ChamberModel& m, double command, ChamberState& s);
// The hysteresis output (the plays' mean; the lag output without hysteresis).
double HysteresisOutput(const ChamberModel& m, const ChamberState& s);

class ArmActuator {
 public:
  using Chambers = std::array<double, kChambers>;

  // `reference` is the arm's initial length; [lo, hi] its length bounds (the map must
  // rise across them).
  ArmActuator(const ActuationParams& params, double reference, double lo, double hi);

  bool ideal() const { return ideal_; }
  const ActuationParams& params() const { return params_; }
  const ChamberModel& chamber(int k) const { return models_[k]; }

  // Every chamber at rest holding `commands`.
  void Rest(const Chambers& commands);
  // Every chamber at rest at `lengths` (commands from the static inverse).
  void RestAt(const Chambers& lengths);
  // One control step; the chambers' lengths afterwards.
  const Chambers& Step(const Chambers& commands);

  const Chambers& lengths() const { return lengths_; }
  const ChamberState& state(int k) const { return states_[k]; }
  void set_state(int k, const ChamberState& s);

  // The quasi-static command for `length`: the static map's inverse.
  double StaticCommand(int k, double length) const { return models_[k].InverseMap(length); }

  // Steps until a command reaches the lag (floor(dead time) + 1), the largest over the
  // chambers: a controller aims at the target that far ahead.
  int horizon_steps() const { return horizon_; }

  // The command in [lo, hi] for chamber k whose length, predicted horizon_steps() ahead
  // with it held, comes closest to `desired`; of equally close ones, the nearest to the
  // chamber's last command (inside the hysteresis band there are many).
  // `settle_steps` lengthens the prediction past the dead time: 0 aims at the first step
  // a command reaches (the fastest, and it overshoots a lag); more lets the lag settle
  // first (slower, no overshoot for the hysteresis to keep).
  double PredictiveCommand(int k, double desired, double lo, double hi, int settle_steps = 0) const;

 private:
  ActuationParams params_;
  bool ideal_;
  int horizon_ = 1;
  std::array<ChamberModel, kChambers> models_;
  std::array<ChamberState, kChambers> states_;
  Chambers lengths_{};
};

}  // namespace softarm::actuation

#endif  // SOFTARM_LIBS_ACTUATION_ACTUATOR_H_

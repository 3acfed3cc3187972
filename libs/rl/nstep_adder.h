// Turns per-step experience of many environment streams into n-step transitions.
//
// Contract: Add(env, ...) takes one environment step of stream `env`. Once a stream holds
// n steps, its oldest step leaves as the transition (s_t, a_t, sum_{k<n} gamma^k r_{t+k},
// s_{t+n}, terminal=false, steps=n). When a step ends the episode, every step still held
// leaves with the shorter remaining horizon: with terminal=true if the episode terminated
// (no bootstrap), terminal=false if it was truncated by a time limit (bootstrap from the
// last next_obs: truncation is not termination). The stream is then empty for the next
// episode. n = 1 passes steps straight through. No allocation after construction.
#ifndef SOFTARM_LIBS_RL_NSTEP_ADDER_H_
#define SOFTARM_LIBS_RL_NSTEP_ADDER_H_

#include <cstdint>
#include <span>
#include <vector>

#include "libs/rl/transition.h"

namespace softarm::rl {

class NStepAdder {
 public:
  // Throws std::invalid_argument unless 1 <= n <= 255 and the sizes are positive.
  NStepAdder(int num_envs, int n, float gamma, int obs_dim, int action_dim);

  // `teacher_action` (empty or action_dim values) travels with obs to the transition
  // that starts at this step.
  void Add(int env, std::span<const float> obs, std::span<const float> action, float reward,
           std::span<const float> next_obs, bool terminal, bool truncated, TransitionSink* sink,
           std::span<const float> teacher_action = {});
  // Drops a stream's pending steps (e.g. when a worker abandons an episode).
  void Clear(int env);
  int pending(int env) const { return streams_[static_cast<std::size_t>(env)].count; }

 private:
  struct Stream {
    int start = 0;  // ring position of the oldest held step
    int count = 0;
    std::vector<float> obs, action, reward, teacher;  // n slots each
    std::vector<std::uint8_t> has_teacher;            // n slots
    std::vector<float> last_next_obs;
  };
  // Emits the oldest held step with a horizon reaching the newest one.
  void EmitOldest(Stream* stream, bool terminal, TransitionSink* sink);

  int n_;
  float gamma_;
  int obs_dim_;
  int action_dim_;
  std::vector<Stream> streams_;
};

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_NSTEP_ADDER_H_

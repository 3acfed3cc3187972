#include "libs/wire/sample_messages.h"

#include <algorithm>
#include <cmath>

#include "libs/wire/limits.h"

namespace softarm::wire {
namespace {

// Cheap deterministic values in [-1, 1].
float Wave(std::uint64_t a, std::uint64_t b) {
  const std::uint64_t x = (a * 2654435761u + b * 40503u) % 2001u;
  return static_cast<float>(x) / 1000.0f - 1.0f;
}

}  // namespace

proto::TransitionBatch SampleTransitionBatch(const std::string& worker_id, std::uint64_t seq,
                                             std::uint32_t count, std::uint32_t obs_dim,
                                             std::uint32_t action_dim) {
  proto::TransitionBatch b;
  b.set_schema_version(kSchemaVersion);
  b.set_worker_id(worker_id);
  b.set_seq(seq);
  b.set_policy_version(seq / 10 + 1);
  b.set_obs_dim(obs_dim);
  b.set_action_dim(action_dim);
  b.set_count(count);
  const std::size_t n = count;
  b.mutable_obs()->Resize(static_cast<int>(n * obs_dim), 0.0f);
  b.mutable_next_obs()->Resize(static_cast<int>(n * obs_dim), 0.0f);
  b.mutable_action()->Resize(static_cast<int>(n * action_dim), 0.0f);
  b.mutable_reward()->Resize(static_cast<int>(n), 0.0f);
  b.mutable_goal()->Resize(static_cast<int>(3 * n), 0.0f);
  b.mutable_episode_id()->Resize(static_cast<int>(n), 0);
  b.mutable_step()->Resize(static_cast<int>(n), 0);
  b.mutable_terminal()->assign(n, '\0');
  b.mutable_truncated()->assign(n, '\0');
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < obs_dim; ++j) {
      b.set_obs(static_cast<int>(i * obs_dim + j), Wave(seq + i, j));
      b.set_next_obs(static_cast<int>(i * obs_dim + j), Wave(seq + i + 1, j));
    }
    for (std::size_t j = 0; j < action_dim; ++j) {
      b.set_action(static_cast<int>(i * action_dim + j), Wave(seq * 7 + i, j + 100));
    }
    b.set_reward(static_cast<int>(i), -std::abs(Wave(seq, i)));
    for (int j = 0; j < 3; ++j) b.set_goal(static_cast<int>(3 * i + j), 0.1f * Wave(seq, 50 + j));
    b.set_episode_id(static_cast<int>(i), seq);
    b.set_step(static_cast<int>(i), static_cast<std::uint32_t>(i));
    (*b.mutable_terminal())[i] = (i + 1 == n) ? 1 : 0;
  }
  return b;
}

proto::ActorWeights SampleActorWeights(std::uint64_t version, std::size_t approx_bytes) {
  // Layers in -> h -> h -> out; parameters ~ in*h + h*h floats of 4 bytes each.
  constexpr std::uint32_t kIn = 32;
  constexpr std::uint32_t kOut = 3;
  const double floats = static_cast<double>(approx_bytes) / 4.0;
  const double in = kIn;
  const double h = (-in + std::sqrt(in * in + 4.0 * floats)) / 2.0;
  const std::uint32_t hidden = std::max<std::uint32_t>(4, static_cast<std::uint32_t>(h));
  proto::ActorWeights w;
  w.set_schema_version(kSchemaVersion);
  w.set_version(version);
  w.set_learner_id("learner");
  w.set_updates(version * 100);
  proto::Network* net = w.mutable_actor();
  net->set_format_version(kNetworkFormatVersion);
  net->set_input_size(kIn);
  const std::uint32_t widths[] = {kIn, hidden, hidden, kOut};
  for (int l = 0; l < 3; ++l) {
    proto::DenseLayer* layer = net->add_layers();
    layer->set_inputs(widths[l]);
    layer->set_outputs(widths[l + 1]);
    layer->set_activation(l == 2 ? proto::ACTIVATION_TANH : proto::ACTIVATION_RELU);
    const std::size_t count = std::size_t{widths[l]} * widths[l + 1];
    layer->mutable_weights()->Resize(static_cast<int>(count), 0.0f);
    for (std::size_t i = 0; i < count; ++i) {
      layer->set_weights(static_cast<int>(i), 0.01f * Wave(version + l, i));
    }
    layer->mutable_biases()->Resize(static_cast<int>(widths[l + 1]), 0.0f);
    for (std::uint32_t i = 0; i < widths[l + 1]; ++i)
      layer->set_biases(static_cast<int>(i), 0.001f * i);
  }
  return w;
}

proto::Metrics SampleMetrics(const std::string& source, std::uint64_t seq) {
  proto::Metrics m;
  m.set_schema_version(kSchemaVersion);
  m.set_source(source);
  m.set_role("worker");
  m.set_time_ns(static_cast<std::int64_t>(seq) * 1000);
  m.set_seq(seq);
  proto::Counter* c = m.add_counters();
  c->set_name("transitions_sent");
  c->set_unit("transitions");
  c->set_value(seq * 1000);
  proto::Gauge* g = m.add_gauges();
  g->set_name("steps_per_s");
  g->set_unit("1/s");
  g->set_value(1234.5 + static_cast<double>(seq));
  return m;
}

proto::EvaluationReport SampleEvaluationReport(std::uint64_t policy_version) {
  proto::EvaluationReport r;
  r.set_schema_version(kSchemaVersion);
  r.set_policy_version(policy_version);
  r.set_evaluator_id("evaluator");
  r.set_time_ns(42);
  for (int i = 0; i < 3; ++i) {
    proto::TaskResult* t = r.add_tasks();
    t->set_task_name("reach_" + std::to_string(i));
    t->set_kind(i == 2 ? proto::TASK_KIND_TRACKING : proto::TASK_KIND_POSITION);
    t->set_success(i != 1);
    t->set_steady_state_error_mm(1.5 * i);
    t->set_steps_to_reach(i == 1 ? -1 : 40 + i);
    t->set_mean_tracking_error_mm(i == 2 ? 3.25 : 0.0);
    t->set_max_tracking_error_mm(i == 2 ? 7.5 : 0.0);
    t->set_steps(200);
    t->set_episode_return(-12.5 * (i + 1));
  }
  r.set_score(0.5 + 0.001 * static_cast<double>(policy_version % 100));
  r.set_success_rate(2.0 / 3.0);
  r.set_is_best(policy_version % 2 == 0);
  r.set_suite_seed(7);
  r.set_updates(policy_version * 100);
  return r;
}

}  // namespace softarm::wire

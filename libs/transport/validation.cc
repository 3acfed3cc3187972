#include "libs/transport/validation.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>

namespace softarm::transport {
namespace {

template <class Values>
bool AllFinite(const Values& values) {
  for (auto v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

std::string SizeDetail(std::string_view field, std::size_t got, std::size_t want) {
  return std::string(field) + " has " + std::to_string(got) + " values, expected " +
         std::to_string(want);
}

Verdict CheckSchema(std::uint32_t version) {
  if (version != kSchemaVersion) {
    return Verdict::Reject(RejectReason::kBadSchemaVersion,
                           "schema_version " + std::to_string(version) + ", expected " +
                               std::to_string(kSchemaVersion));
  }
  return Verdict::Ok();
}

}  // namespace

std::string_view RejectReasonName(RejectReason reason) {
  switch (reason) {
    case RejectReason::kOversized:
      return "oversized";
    case RejectReason::kUnparsable:
      return "unparsable";
    case RejectReason::kBadSchemaVersion:
      return "bad_schema_version";
    case RejectReason::kBadShape:
      return "bad_shape";
    case RejectReason::kNonFinite:
      return "non_finite";
    case RejectReason::kOutOfBounds:
      return "out_of_bounds";
    case RejectReason::kDuplicate:
      return "duplicate";
    case RejectReason::kWrongKind:
      return "wrong_kind";
    case RejectReason::kCallbackError:
      return "callback_error";
  }
  return "unknown";
}

std::string_view KindOf(Topic topic) {
  switch (topic) {
    case Topic::kTransitions:
      return "softarm.proto.TransitionBatch";
    case Topic::kWeights:
      return "softarm.proto.ActorWeights";
    case Topic::kMetrics:
      return "softarm.proto.Metrics";
    case Topic::kEvalReports:
      return "softarm.proto.EvaluationReport";
    case Topic::kPolicyRequest:
      return "softarm.proto.PolicyRequest";
    case Topic::kPolicyReply:
      return "softarm.proto.PolicyReply";
  }
  return "";
}

Verdict ValidateNetwork(const proto::Network& network, const ValidationLimits& limits) {
  if (network.format_version() != kNetworkFormatVersion) {
    return Verdict::Reject(RejectReason::kBadSchemaVersion,
                           "network format_version " + std::to_string(network.format_version()));
  }
  if (network.layers_size() == 0 ||
      static_cast<std::uint32_t>(network.layers_size()) > limits.max_layers) {
    return Verdict::Reject(RejectReason::kBadShape,
                           "network has " + std::to_string(network.layers_size()) + " layers");
  }
  std::uint32_t width = network.input_size();
  for (int i = 0; i < network.layers_size(); ++i) {
    const proto::DenseLayer& layer = network.layers(i);
    const std::string where = "layer " + std::to_string(i);
    if (layer.inputs() == 0 || layer.outputs() == 0 || layer.inputs() > limits.max_layer_width ||
        layer.outputs() > limits.max_layer_width) {
      return Verdict::Reject(RejectReason::kBadShape, where + " has a zero or huge size");
    }
    if (layer.inputs() != width) {
      return Verdict::Reject(RejectReason::kBadShape,
                             where + " takes " + std::to_string(layer.inputs()) +
                                 " inputs but the previous stage gives " + std::to_string(width));
    }
    const std::size_t want = std::size_t{layer.inputs()} * layer.outputs();
    if (static_cast<std::size_t>(layer.weights_size()) != want) {
      return Verdict::Reject(RejectReason::kBadShape,
                             SizeDetail(where + " weights", layer.weights_size(), want));
    }
    if (static_cast<std::uint32_t>(layer.biases_size()) != layer.outputs()) {
      return Verdict::Reject(RejectReason::kBadShape,
                             SizeDetail(where + " biases", layer.biases_size(), layer.outputs()));
    }
    if (!proto::Activation_IsValid(layer.activation()) ||
        layer.activation() == proto::ACTIVATION_UNSPECIFIED) {
      return Verdict::Reject(RejectReason::kBadShape, where + " has no valid activation");
    }
    if (!AllFinite(layer.weights()) || !AllFinite(layer.biases())) {
      return Verdict::Reject(RejectReason::kNonFinite, where + " has a non-finite parameter");
    }
    width = layer.outputs();
  }
  for (const auto* scaling : {&network.output_scale(), &network.output_bias()}) {
    if (!scaling->empty() && static_cast<std::uint32_t>(scaling->size()) != width) {
      return Verdict::Reject(RejectReason::kBadShape,
                             SizeDetail("output scaling", scaling->size(), width));
    }
    if (!AllFinite(*scaling)) {
      return Verdict::Reject(RejectReason::kNonFinite, "output scaling is non-finite");
    }
  }
  return Verdict::Ok();
}

Verdict ValidateTransitionBatch(const proto::TransitionBatch& batch,
                                const ValidationLimits& limits) {
  if (Verdict v = CheckSchema(batch.schema_version()); !v.ok) return v;
  if (batch.worker_id().empty()) return Verdict::Reject(RejectReason::kBadShape, "no worker_id");
  if (batch.obs_dim() == 0 || batch.obs_dim() > limits.max_obs_dim || batch.action_dim() == 0 ||
      batch.action_dim() > limits.max_action_dim || batch.count() == 0 ||
      batch.count() > limits.max_batch_count) {
    return Verdict::Reject(RejectReason::kBadShape,
                           "dims obs " + std::to_string(batch.obs_dim()) + " action " +
                               std::to_string(batch.action_dim()) + " count " +
                               std::to_string(batch.count()) + " out of range");
  }
  const std::size_t n = batch.count();
  const std::size_t obs = n * batch.obs_dim();
  const std::size_t act = n * batch.action_dim();
  struct Expect {
    const char* field;
    std::size_t got;
    std::size_t want;
  };
  const Expect sizes[] = {
      {"obs", static_cast<std::size_t>(batch.obs_size()), obs},
      {"next_obs", static_cast<std::size_t>(batch.next_obs_size()), obs},
      {"action", static_cast<std::size_t>(batch.action_size()), act},
      {"reward", static_cast<std::size_t>(batch.reward_size()), n},
      {"terminal", batch.terminal().size(), n},
      {"truncated", batch.truncated().size(), n},
  };
  for (const Expect& e : sizes) {
    if (e.got != e.want)
      return Verdict::Reject(RejectReason::kBadShape, SizeDetail(e.field, e.got, e.want));
  }
  // Optional per-transition fields: absent, or one entry (goal: three) per transition.
  const Expect optional_sizes[] = {
      {"goal", static_cast<std::size_t>(batch.goal_size()), 3 * n},
      {"episode_id", static_cast<std::size_t>(batch.episode_id_size()), n},
      {"step", static_cast<std::size_t>(batch.step_size()), n},
      {"horizon", batch.horizon().size(), n},
  };
  for (const Expect& e : optional_sizes) {
    if (e.got != 0 && e.got != e.want) {
      return Verdict::Reject(RejectReason::kBadShape, SizeDetail(e.field, e.got, e.want));
    }
  }
  for (char h : batch.horizon()) {
    if (static_cast<unsigned char>(h) < 1) {
      return Verdict::Reject(RejectReason::kOutOfBounds, "horizon byte 0 (must be 1..255)");
    }
  }
  if (!AllFinite(batch.obs()) || !AllFinite(batch.next_obs()) || !AllFinite(batch.action()) ||
      !AllFinite(batch.reward()) || !AllFinite(batch.goal())) {
    return Verdict::Reject(RejectReason::kNonFinite, "non-finite value in a transition");
  }
  for (float a : batch.action()) {
    if (a < -1.0f || a > 1.0f) {
      return Verdict::Reject(RejectReason::kOutOfBounds,
                             "action " + std::to_string(a) + " outside [-1, 1]");
    }
  }
  for (float r : batch.reward()) {
    if (r < limits.reward_min || r > limits.reward_max) {
      return Verdict::Reject(RejectReason::kOutOfBounds,
                             "reward " + std::to_string(r) + " outside limits");
    }
  }
  for (const std::string* flags : {&batch.terminal(), &batch.truncated()}) {
    for (char c : *flags) {
      if (c != 0 && c != 1) return Verdict::Reject(RejectReason::kOutOfBounds, "flag byte not 0/1");
    }
  }
  return Verdict::Ok();
}

Verdict ValidateActorWeights(const proto::ActorWeights& weights, const ValidationLimits& limits) {
  if (Verdict v = CheckSchema(weights.schema_version()); !v.ok) return v;
  if (weights.version() == 0) return Verdict::Reject(RejectReason::kBadShape, "weights version 0");
  if (!weights.has_actor()) return Verdict::Reject(RejectReason::kBadShape, "no actor network");
  // One ack per worker; far more than any run has workers means a malformed message.
  if (weights.acks_size() > 4096) return Verdict::Reject(RejectReason::kBadShape, "too many acks");
  for (const proto::WorkerAck& a : weights.acks()) {
    if (a.worker_id().empty() || a.worker_id().size() > 256) {
      return Verdict::Reject(RejectReason::kBadShape, "ack without a valid worker id");
    }
  }
  return ValidateNetwork(weights.actor(), limits);
}

Verdict ValidateMetrics(const proto::Metrics& metrics, const ValidationLimits&) {
  if (Verdict v = CheckSchema(metrics.schema_version()); !v.ok) return v;
  if (metrics.source().empty()) return Verdict::Reject(RejectReason::kBadShape, "no source");
  for (const proto::Counter& c : metrics.counters()) {
    if (c.name().empty()) return Verdict::Reject(RejectReason::kBadShape, "unnamed counter");
  }
  for (const proto::Gauge& g : metrics.gauges()) {
    if (g.name().empty()) return Verdict::Reject(RejectReason::kBadShape, "unnamed gauge");
    if (!std::isfinite(g.value())) {
      return Verdict::Reject(RejectReason::kNonFinite, "gauge " + g.name() + " is non-finite");
    }
  }
  return Verdict::Ok();
}

Verdict ValidateEvaluationReport(const proto::EvaluationReport& report, const ValidationLimits&) {
  if (Verdict v = CheckSchema(report.schema_version()); !v.ok) return v;
  if (!std::isfinite(report.score()) || !std::isfinite(report.success_rate())) {
    return Verdict::Reject(RejectReason::kNonFinite, "non-finite score");
  }
  if (report.success_rate() < 0.0 || report.success_rate() > 1.0) {
    return Verdict::Reject(RejectReason::kOutOfBounds, "success_rate outside [0, 1]");
  }
  for (const proto::TaskResult& task : report.tasks()) {
    if (!proto::TaskKind_IsValid(task.kind())) {
      return Verdict::Reject(RejectReason::kBadShape, "task " + task.task_name() + " kind unknown");
    }
    for (double v : {task.steady_state_error_mm(), task.mean_tracking_error_mm(),
                     task.max_tracking_error_mm(), task.episode_return()}) {
      if (!std::isfinite(v)) {
        return Verdict::Reject(RejectReason::kNonFinite,
                               "task " + task.task_name() + " non-finite");
      }
    }
  }
  return Verdict::Ok();
}

Verdict ValidatePolicyRequest(const proto::PolicyRequest& request, const ValidationLimits&) {
  if (Verdict v = CheckSchema(request.schema_version()); !v.ok) return v;
  if (request.client_id().empty() || request.request_id() == 0) {
    return Verdict::Reject(RejectReason::kBadShape, "request without client_id/request_id");
  }
  return Verdict::Ok();
}

Verdict ValidatePolicyReply(const proto::PolicyReply& reply, const ValidationLimits& limits) {
  if (Verdict v = CheckSchema(reply.schema_version()); !v.ok) return v;
  if (reply.client_id().empty() || reply.request_id() == 0) {
    return Verdict::Reject(RejectReason::kBadShape, "reply without client_id/request_id");
  }
  if (reply.found()) {
    if (Verdict v = ValidateActorWeights(reply.policy(), limits); !v.ok) {
      v.detail = "policy: " + v.detail;
      return v;
    }
    if (Verdict v = ValidateEvaluationReport(reply.report(), limits); !v.ok) {
      v.detail = "report: " + v.detail;
      return v;
    }
  }
  return Verdict::Ok();
}

SequenceTracker::Result SequenceTracker::Observe(std::string_view sender, std::uint64_t seq) {
  auto it = last_.find(std::string(sender));
  if (it == last_.end()) {
    last_.emplace(std::string(sender), seq);
    return {};
  }
  if (seq <= it->second) return {Outcome::kDuplicate, 0};
  const std::uint64_t missing = seq - it->second - 1;
  it->second = seq;
  if (missing > 0) return {Outcome::kGap, missing};
  return {};
}

std::uint64_t RejectStats::rejected_total() const {
  std::uint64_t total = 0;
  for (std::uint64_t r : rejected) total += r;
  return total;
}

SenderStats& RejectCounters::SenderLocked(std::string_view sender) {
  auto it = senders_.find(sender);
  if (it == senders_.end()) {
    it = senders_.emplace(std::string(sender), SenderStats{}).first;
    it->second.sender = std::string(sender);
  }
  return it->second;
}

void RejectCounters::Accept(std::string_view sender) {
  std::lock_guard lock(mu_);
  ++totals_.accepted;
  ++SenderLocked(sender).accepted;
}

void RejectCounters::Gap(std::string_view sender, std::uint64_t missing) {
  std::lock_guard lock(mu_);
  ++totals_.gaps;
  totals_.missing += missing;
  SenderStats& s = SenderLocked(sender);
  ++s.gaps;
  s.missing += missing;
}

void RejectCounters::Reject(std::string_view sender, RejectReason reason) {
  const auto i = static_cast<std::size_t>(reason);
  std::lock_guard lock(mu_);
  ++totals_.rejected[i];
  ++SenderLocked(sender).rejected[i];
}

RejectStats RejectCounters::Snapshot() const {
  std::lock_guard lock(mu_);
  RejectStats out = totals_;
  out.topic = topic_;
  out.senders.clear();
  for (const auto& [name, stats] : senders_) out.senders.push_back(stats);
  return out;
}

void AppendRejectCounters(const RejectStats& stats, std::string_view prefix,
                          proto::Metrics* metrics) {
  const std::string base = std::string(prefix) + "." + std::string(TopicBaseName(stats.topic));
  auto add = [&](const std::string& name, std::uint64_t value) {
    proto::Counter* c = metrics->add_counters();
    c->set_name(name);
    c->set_unit("samples");
    c->set_value(value);
  };
  add(base + ".accepted", stats.accepted);
  add(base + ".gaps", stats.gaps);
  add(base + ".missing", stats.missing);
  for (std::size_t i = 0; i < kRejectReasonCount; ++i) {
    add(base + ".rejected." + std::string(RejectReasonName(static_cast<RejectReason>(i))),
        stats.rejected[i]);
  }
}

void LogReject(Topic topic, std::string_view sender, RejectReason reason, std::string_view detail) {
  // One slot per (topic, reason): a flood of one kind of bad sample costs one line per
  // second, and does not hide a different problem on another topic.
  static std::array<std::atomic<std::int64_t>, kTopicCount * kRejectReasonCount> last_ns{};
  static std::array<std::atomic<std::uint64_t>, kTopicCount * kRejectReasonCount> suppressed{};
  const std::size_t slot =
      static_cast<std::size_t>(topic) * kRejectReasonCount + static_cast<std::size_t>(reason);
  const std::int64_t now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::steady_clock::now().time_since_epoch())
                               .count();
  std::int64_t last = last_ns[slot].load(std::memory_order_relaxed);
  if ((last != 0 && now - last < 1'000'000'000) ||
      !last_ns[slot].compare_exchange_strong(last, now, std::memory_order_relaxed)) {
    suppressed[slot].fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const std::uint64_t skipped = suppressed[slot].exchange(0, std::memory_order_relaxed);
  spdlog::warn("transport: dropped {} sample from {}: {} ({}){}", TopicBaseName(topic), sender,
               RejectReasonName(reason), detail,
               skipped ? fmt::format(" [+{} similar suppressed]", skipped) : std::string());
}

}  // namespace softarm::transport

#include "libs/eval/reports_codec.h"

#include <cstdint>

#include "libs/wire/limits.h"

namespace softarm::eval {

proto::EvaluationReport ToProto(const EvalReport& r) {
  proto::EvaluationReport p;
  p.set_schema_version(wire::kSchemaVersion);
  for (const TaskResult& t : r.tasks) {
    proto::TaskResult* q = p.add_tasks();
    q->set_task_name(t.name);
    q->set_kind(t.tracking ? proto::TASK_KIND_TRACKING : proto::TASK_KIND_POSITION);
    q->set_success(t.success);
    q->set_steady_state_error_mm(t.steady_state_error_mm);
    q->set_steps_to_reach(t.steps_to_reach);
    q->set_mean_tracking_error_mm(t.mean_error_mm);
    q->set_max_tracking_error_mm(t.max_error_mm);
    q->set_steps(static_cast<std::uint32_t>(t.trace.size()));
    q->set_unreachable(t.unreachable);
    q->set_speed_mm_per_step(t.speed_mm_per_step);
  }
  for (const SpeedResult& s : r.by_speed) {
    proto::TrackingSpeed* q = p.add_tracking_by_speed();
    q->set_speed_mm_per_step(s.speed_mm_per_step);
    q->set_count(static_cast<std::uint32_t>(s.count));
    q->set_unreachable(static_cast<std::uint32_t>(s.unreachable));
    q->set_mean_mm(s.mean_mm);
    q->set_max_mm(s.max_mm);
  }
  p.set_unreachable_count(static_cast<std::uint32_t>(r.unreachable_count));
  p.set_score(r.score);
  p.set_success_rate(r.position_success_rate);
  p.set_position_success_rate(r.position_success_rate);
  p.set_steady_state_mean_mm(r.steady_state_mean_mm);
  p.set_steady_state_p95_mm(r.steady_state_p95_mm);
  p.set_steady_state_max_mm(r.steady_state_max_mm);
  p.set_tracking_mean_mm(r.tracking_mean_mm);
  p.set_tracking_max_mm(r.tracking_max_mm);
  p.set_mean_steps_to_reach(r.mean_steps_to_reach);
  p.set_meets_paper_bars(r.meets_paper_bars);
  return p;
}

}  // namespace softarm::eval

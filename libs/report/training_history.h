// A run's training history as its metrics log tells it (the evaluation curve, wall time,
// learner updates and worker env steps), and the figures drawn from it: the report's
// comparison of runs and `softarm train`'s end-of-run curves.
//
// Contract: pure functions; a log without entries gives an empty history (zero wall
// time, no points), never an error.
#ifndef SOFTARM_LIBS_REPORT_TRAINING_HISTORY_H_
#define SOFTARM_LIBS_REPORT_TRAINING_HISTORY_H_

#include <cstdint>
#include <string>
#include <vector>

#include "libs/plot/svg_chart.h"
#include "libs/report/metrics_log.h"
#include "proto/evaluation.pb.h"

namespace softarm::report {

// One evaluation of a learned policy (baseline reports are left out).
struct CurvePoint {
  double seconds = 0;  // since the log's first entry
  double env_steps = 0;
  double updates = 0;
  double position_success = 0;
  double steady_mean_mm = 0;    // NaN when the log has no number
  double tracking_mean_mm = 0;  // NaN when the log has no number
  bool paper_bars = false;
  bool precision_goal = false;  // eval::MeetsPrecisionGoal of the report's numbers
};

struct TrainingHistory {
  std::vector<CurvePoint> curve;  // log order (a replayed report appears again)
  double wall_s = 0;              // first entry to the latest time logged
  double updates = 0;             // the learner's largest "updates" counter
  double env_steps = 0;           // each worker's largest "env_steps" counter, summed
};

TrainingHistory HistoryFromLog(const MetricsLog& log);

// Seconds to the first point with `flag` set; NaN when none has it.
double FirstTime(const TrainingHistory& history, bool CurvePoint::*flag);

struct NamedHistory {
  std::string name;
  const TrainingHistory* history = nullptr;  // must outlive the call
};

// `softarm report`'s training_curves.svg: position success and errors against wall time
// and transitions, one series per run.
plot::Figure TrainingCurvesFigure(const std::vector<NamedHistory>& runs);

// `softarm train`'s plots/training.svg: score and errors of each report (arrival order)
// against seconds since `start_ns` and against transitions.
plot::Figure TrainProgressFigure(const std::vector<proto::EvaluationReport>& reports,
                                 std::int64_t start_ns);

}  // namespace softarm::report

#endif  // SOFTARM_LIBS_REPORT_TRAINING_HISTORY_H_

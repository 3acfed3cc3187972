// `softarm watch`'s table: one row per process of a run and the evaluation summary, each
// row fitted to the terminal's width as the progress line is (fields shortened, then
// dropped, least important first), so that no row wraps in an 80-column terminal.
//
// Contract: pure formatting of a RunView at `now`; no I/O, nothing blocks or fails.
// Rates are the view's smoothed ones (RunView, kRateWindow), a worker held back by the
// learner says "waiting" rather than showing 0/s, and training figures carry their age
// when it is old.
#ifndef SOFTARM_SERVICES_TRAIN_WATCH_TABLE_H_
#define SOFTARM_SERVICES_TRAIN_WATCH_TABLE_H_

#include <chrono>
#include <string>

#include "services/train/run_monitor.h"

namespace softarm::train {

// Lines end with "\n"; none is longer than `columns` (at least 40 is assumed).
std::string FormatWatchTable(const RunView& view, int columns,
                             std::chrono::steady_clock::time_point now);

}  // namespace softarm::train

#endif  // SOFTARM_SERVICES_TRAIN_WATCH_TABLE_H_

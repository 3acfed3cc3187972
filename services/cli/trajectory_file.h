// The CSV of timed target points that `softarm play --trajectory-file` reads: a header
// `step,x,y,z`, then one row per point with integer steps strictly increasing from 0 (at
// most kMaxTrajectoryStep) and finite coordinates in mm. Blank lines and lines starting
// with '#' are ignored.
//
// Contract: ParseTrajectoryCsv() reads only `text` (the caller reads the file, capped at
// wire::kMaxTrajectoryFileBytes) and fails with a BadInput "LINE: problem" for the first
// bad line; it never throws or crashes on any input (fuzzed: tests/fuzz).
#ifndef SOFTARM_SERVICES_CLI_TRAJECTORY_FILE_H_
#define SOFTARM_SERVICES_CLI_TRAJECTORY_FILE_H_

#include <string>
#include <string_view>

#include "libs/env/tasks.h"
#include "libs/util/result.h"

namespace softarm::cli {

inline constexpr long long kMaxTrajectoryStep = 1000000;

util::Result<env::Trajectory> ParseTrajectoryCsv(std::string_view text, const std::string& name,
                                                 int settle_steps);

}  // namespace softarm::cli

#endif  // SOFTARM_SERVICES_CLI_TRAJECTORY_FILE_H_

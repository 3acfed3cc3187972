// <run>/gemm_plan.pb: the learner's measured GEMM kernel per shape (nn::GemmPlan()),
// kept so that a restart on the same CPU and build reuses it instead of measuring again.
//
// Contract: SaveGemmPlan() writes the plan with this process's CPU and build
// (GemmPlanCpu(), GemmPlanBuild()) atomically (util::WriteFileAtomically); the write's
// IoError when it cannot. ReadGemmPlan() returns the entries of a file made on this CPU
// and build; an Error saying why when there is none (NotFound), it does not parse or is larger than
// kMaxGemmPlanBytes, it was made on another CPU or build, or an entry names an unknown
// kernel or a non-positive shape (the whole file is then refused: a crafted file cannot
// make the learner run a kernel the CPU lacks, since nn::LoadGemmPlan() also refuses
// those). Blocks on disk I/O only.
#ifndef SOFTARM_LIBS_RL_GEMM_PLAN_FILE_H_
#define SOFTARM_LIBS_RL_GEMM_PLAN_FILE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "libs/nn/gemm.h"
#include "libs/util/result.h"

namespace softarm::rl {

inline constexpr std::uint64_t kMaxGemmPlanBytes = 1 << 20;

std::string GemmPlanCpu();
std::string GemmPlanBuild();

util::Status SaveGemmPlan(const std::string& path, const std::vector<nn::GemmPlanEntry>& entries);
util::Result<std::vector<nn::GemmPlanEntry>> ReadGemmPlan(const std::string& path);

// One line for the log: "14 shapes: 10 packed_avx512_32x12, 2 one_row_avx2, ...".
std::string DescribeGemmPlan(const std::vector<nn::GemmPlanEntry>& entries);
// One shape: "nn_400x256x400 -> packed_avx512_32x12 (packed_avx512_32x12 41.2 us,
// reference 57.0 us, ...)".
std::string DescribeGemmPlanEntry(const nn::GemmPlanEntry& entry);

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_GEMM_PLAN_FILE_H_

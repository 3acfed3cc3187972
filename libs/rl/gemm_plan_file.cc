#include "libs/rl/gemm_plan_file.h"

#include <cstdio>
#include <map>

#include "libs/nn/cpu_features.h"
#include "libs/util/atomic_file.h"
#include "libs/util/version.h"
#include "proto/gemm_plan.pb.h"

namespace softarm::rl {

std::string GemmPlanCpu() { return nn::CpuModel() + " [" + nn::CpuFeatureList() + "]"; }

std::string GemmPlanBuild() {
  return std::string(util::Version()) + " " + std::string(util::GitCommit()) + " " __VERSION__;
}

util::Status SaveGemmPlan(const std::string& path, const std::vector<nn::GemmPlanEntry>& entries) {
  proto::GemmPlan plan;
  plan.set_cpu(GemmPlanCpu());
  plan.set_build(GemmPlanBuild());
  for (const nn::GemmPlanEntry& e : entries) {
    proto::GemmPlanShape* s = plan.add_shapes();
    s->set_trans_a(e.shape.trans_a == nn::Trans::kYes);
    s->set_trans_b(e.shape.trans_b == nn::Trans::kYes);
    s->set_m(e.shape.m);
    s->set_n(e.shape.n);
    s->set_k(e.shape.k);
    s->set_lda(e.shape.lda);
    s->set_ldb(e.shape.ldb);
    s->set_ldc(e.shape.ldc);
    s->set_kernel(nn::GemmChoiceName(e.choice));
    s->set_measured(e.measured);
    for (const auto& [choice, seconds] : e.seconds) {
      proto::GemmKernelTime* t = s->add_times();
      t->set_kernel(nn::GemmChoiceName(choice));
      t->set_seconds(seconds);
    }
  }
  return util::WriteFileAtomically(path, plan.SerializeAsString());
}

util::Result<std::vector<nn::GemmPlanEntry>> ReadGemmPlan(const std::string& path) {
  SOFTARM_ASSIGN_OR_RETURN(const std::string contents, util::ReadFile(path, kMaxGemmPlanBytes));
  proto::GemmPlan plan;
  if (!plan.ParseFromString(contents)) {
    return util::BadInput(path + " is not a GEMM plan (it does not parse)");
  }
  if (plan.cpu() != GemmPlanCpu()) {
    return util::BadInput(path + " was measured on another CPU (" + plan.cpu() + ")");
  }
  if (plan.build() != GemmPlanBuild()) {
    return util::BadInput(path + " was measured by another build (" + plan.build() + ")");
  }
  std::vector<nn::GemmPlanEntry> entries;
  for (int i = 0; i < plan.shapes_size(); ++i) {
    const proto::GemmPlanShape& s = plan.shapes(i);
    const std::optional<nn::GemmChoice> choice = nn::ParseGemmChoice(s.kernel());
    if (!choice) {
      return util::BadInput(path + ": shape " + std::to_string(i) + " names an unknown kernel '" +
                            s.kernel() + "'");
    }
    if (s.m() <= 0 || s.n() <= 0 || s.k() <= 0 || s.lda() <= 0 || s.ldb() <= 0 || s.ldc() < s.m()) {
      return util::BadInput(path + ": shape " + std::to_string(i) + " is not a valid product");
    }
    nn::GemmPlanEntry e;
    e.shape = {s.trans_a() ? nn::Trans::kYes : nn::Trans::kNo,
               s.trans_b() ? nn::Trans::kYes : nn::Trans::kNo,
               s.m(),
               s.n(),
               s.k(),
               s.lda(),
               s.ldb(),
               s.ldc()};
    e.choice = *choice;
    e.measured = s.measured();
    for (const proto::GemmKernelTime& t : s.times()) {
      if (const std::optional<nn::GemmChoice> c = nn::ParseGemmChoice(t.kernel())) {
        e.seconds.emplace_back(*c, t.seconds());
      }
    }
    entries.push_back(std::move(e));
  }
  return entries;
}

std::string DescribeGemmPlan(const std::vector<nn::GemmPlanEntry>& entries) {
  std::map<std::string, int> counts;
  int fixed = 0;
  for (const nn::GemmPlanEntry& e : entries) {
    ++counts[nn::GemmChoiceName(e.choice)];
    fixed += e.measured ? 0 : 1;
  }
  std::string out = std::to_string(entries.size());
  out += " shapes:";
  for (const auto& [name, count] : counts) {
    out += ' ';
    out += std::to_string(count);
    out += ' ';
    out += name;
  }
  if (fixed > 0) {
    out += " (";
    out += std::to_string(fixed);
    out += " by the fixed rule, unmeasured)";
  }
  return out;
}

std::string DescribeGemmPlanEntry(const nn::GemmPlanEntry& entry) {
  std::string out = nn::GemmShapeName(entry.shape) + " -> " + nn::GemmChoiceName(entry.choice);
  if (!entry.measured) return out + " (fixed rule)";
  out += " (";
  for (std::size_t i = 0; i < entry.seconds.size(); ++i) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s%s %.1f us", i == 0 ? "" : ", ",
                  nn::GemmChoiceName(entry.seconds[i].first), 1e6 * entry.seconds[i].second);
    out += buf;
  }
  return out + ")";
}

}  // namespace softarm::rl

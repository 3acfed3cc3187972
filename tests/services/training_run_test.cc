// The three apps together in one process over the in-process transport: the smallest
// whole training run, without DDS or child processes.
#include <gtest/gtest.h>

#include "services/evaluator/evaluator_app.h"
#include "services/learner/learner_app.h"
#include "services/worker/worker_app.h"
#include "tests/services/app_test_support.h"

namespace softarm::services {
namespace {

using namespace std::chrono_literals;
using testing::RunningApp;
using testing::SmallRun;

TEST(TrainingRunTest, LearnerWorkerAndEvaluatorTrainInOneProcess) {
  SmallRun run;
  auto side = run.Join();
  transport::Subscriber<proto::EvaluationReport> reports(*side);
  auto learner_side = run.Join();
  auto worker_side = run.Join();
  auto evaluator_side = run.Join();
  RunningApp<LearnerApp> learner(run.config(), *learner_side);
  RunningApp<EvaluatorApp> evaluator(run.config(), *evaluator_side);
  RunningApp<WorkerApp> worker(run.config(), *worker_side);

  // A report on a policy the learner trained from the worker's data.
  bool trained = false;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (!trained && std::chrono::steady_clock::now() < deadline) {
    if (auto r = reports.WaitFor(1s)) trained = r->updates() > 0 && r->env_steps() > 0;
  }
  EXPECT_TRUE(trained);
  EXPECT_EQ(worker.Join(), 0);
  EXPECT_EQ(learner.Join(), 0);
  EXPECT_EQ(evaluator.Join(), 0);
  EXPECT_TRUE(std::filesystem::exists(run.dir() / "best_policy.pb"));
}

}  // namespace
}  // namespace softarm::services

// Starts the run's processes as children and keeps them running.
//
// Contract: Start() forks and execs each child with stdout/stderr appended to its log
// file. Poll() reaps exited children without blocking and restarts a child that died
// while the supervisor was not stopping, after a backoff that doubles per restart (0.5 s,
// 1 s, 2 s, ... capped at 8 s); past max_restarts it marks the child failed. A child that
// exits with status 2 (bad flags or configuration: it would fail the same way again) is
// marked failed at once, not restarted. StopAll() sends SIGTERM, waits up to `grace` for
// every child, then SIGKILLs the rest, and records how each one ended: a child that
// exits non-zero on the way out (e.g. its final checkpoint could not be written) or had
// to be killed is listed by StopFailures(). Children run in their own process group and
// get SIGTERM when the supervisor dies (PR_SET_PDEATHSIG). Not thread-safe: one
// supervising thread.
#ifndef SOFTARM_SERVICES_TRAIN_SUPERVISOR_H_
#define SOFTARM_SERVICES_TRAIN_SUPERVISOR_H_

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace softarm::train {

struct ChildSpec {
  std::string name;               // e.g. "worker-1"
  std::vector<std::string> argv;  // argv[0] is the executable path
  std::string log_path;
};

class Supervisor {
 public:
  explicit Supervisor(int max_restarts) : max_restarts_(max_restarts) {}
  ~Supervisor();

  void Add(ChildSpec spec);
  void StartAll();
  // Reaps and restarts; returns lines describing what happened (for the user).
  std::vector<std::string> Poll();
  void StopAll(std::chrono::milliseconds grace);

  bool any_failed() const;
  // What made children fail (restart limit, bad configuration), one line each.
  std::vector<std::string> Failures() const;
  // Children that ended badly during StopAll(), one line each ("learner exited with
  // status 1").
  const std::vector<std::string>& StopFailures() const { return stop_failures_; }
  int restarts() const;
  // pid of a running child by name, -1 if none (tests and fault injection use it).
  pid_t pid(const std::string& name) const;

 private:
  struct Child {
    ChildSpec spec;
    pid_t pid = -1;
    int restarts = 0;
    bool failed = false;
    std::string failure;  // why, when failed
    std::chrono::steady_clock::time_point restart_at{};
  };
  void Launch(Child& c);

  std::vector<Child> children_;
  int max_restarts_;
  bool stopping_ = false;
  std::vector<std::string> stop_failures_;
};

}  // namespace softarm::train

#endif  // SOFTARM_SERVICES_TRAIN_SUPERVISOR_H_

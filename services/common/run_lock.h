// One holder per role and run: the learner holds <run>/learner.lock, the evaluator
// <run>/evaluator.lock, for as long as it runs.
//
// Contract: Acquire() creates the run folder if needed, opens the lock file and takes
// an exclusive flock() without waiting. On success it reads the record the previous
// holder left in the file (its incarnation: the proof a successor gives its followers,
// see incarnation.h), then replaces it with this holder's record (host, pid, incarnation,
// start) and returns the lock; the destructor releases it (the kernel also releases it
// when the process dies, however it dies). When another process holds the lock it
// returns nullopt with `error` naming the holder from its record. Locks are per open
// file, so two apps in one process exclude each other too. On NFS flock() is emulated
// with fcntl locks (Linux >= 2.6.12); the run folder should be local (docs/operations.md).
#ifndef SOFTARM_SERVICES_COMMON_RUN_LOCK_H_
#define SOFTARM_SERVICES_COMMON_RUN_LOCK_H_

#include <optional>
#include <string>

#include "proto/identity.pb.h"

namespace softarm::services {

class RunLock {
 public:
  static std::optional<RunLock> Acquire(const std::string& run_dir, const std::string& role,
                                        const proto::ProcessIdentity& holder, std::string* error);
  // Whether someone holds the lock now (a check, not a hold); when held, `holder` is its
  // record as text.
  static bool Held(const std::string& run_dir, const std::string& role, std::string* holder);

  RunLock(RunLock&& other) noexcept;
  RunLock& operator=(RunLock&& other) noexcept;
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;
  ~RunLock();

  const std::string& path() const { return path_; }
  // The incarnation of the previous holder of this run ("" for the first one).
  const std::string& previous_incarnation() const { return previous_incarnation_; }

 private:
  RunLock(int fd, std::string path, std::string previous)
      : fd_(fd), path_(std::move(path)), previous_incarnation_(std::move(previous)) {}
  int fd_ = -1;
  std::string path_;
  std::string previous_incarnation_;
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_COMMON_RUN_LOCK_H_

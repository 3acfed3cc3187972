// One holder per role and run: the learner holds <run>/learner.lock, the evaluator
// <run>/evaluator.lock, for as long as it runs.
//
// Contract: Acquire() creates the run folder if needed, opens the lock file and takes
// an exclusive flock() without waiting. On success it reads the record the previous
// holder left in the file (its incarnation: the proof a successor gives its followers,
// see incarnation.h), then replaces it with this holder's record (host, pid, incarnation,
// start, and `alive=`: unix seconds, rewritten every kHeartbeatPeriod by a thread of the
// lock, 0 once released) and returns the lock; the destructor marks the record released
// and releases the lock (the kernel also releases it when the process dies, however it
// dies, but then the heartbeat stops without the release mark). When another process
// holds the lock it returns nullopt with `error` naming the holder from its record.
// Locks are per open file, so two apps in one process exclude each other too.
//
// Several hosts (docs/operations.md "Several hosts"): the run folder belongs to the
// learner's and evaluator's host. If two hosts share it (NFS, SMB, sshfs, ...), flock()
// may not reach from one host to the other, and two learners would both "hold" the lock
// and write one run's checkpoints. Two guards:
// - Acquire() refuses (nullopt, `error` says why) when the lock was free but the record
//   was left by a holder that did not release it, whose heartbeat is younger than
//   kStaleAfter, and which is on another host, or on this host with its pid running:
//   that holder is alive and its lock does not reach this one (a shared folder, or one
//   reached by two paths such as a FUSE view). A holder that crashed is taken over at
//   once on its own host (its pid is gone) and after kStaleAfter from another host.
// - CheckLocalRunRoot() refuses a run.root on a network or FUSE filesystem before
//   anything joins DDS, unless run.allow_network_root.
#ifndef SOFTARM_SERVICES_COMMON_RUN_LOCK_H_
#define SOFTARM_SERVICES_COMMON_RUN_LOCK_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "proto/identity.pb.h"

namespace softarm::services {

struct RunConfig;

// The name of the filesystem holding `path` (or its nearest existing ancestor) when it
// is a network or FUSE filesystem (nfs, cifs, smb2, fuse, ceph, 9p, afs, gfs2, ocfs2,
// lustre, glusterfs via fuse, ...), else nullopt (local: ext4, xfs, btrfs, tmpfs,
// overlay, ...). Reads statfs(2) only.
std::optional<std::string> NetworkFilesystem(const std::string& path);
// The same classification of a statfs f_type (exposed for tests).
std::optional<std::string> NetworkFilesystemName(long f_type);

// Throws ConfigError naming run.root when config.run_root is on a network or FUSE
// filesystem and run.allow_network_root is false. Called by the learner, the evaluator
// and `softarm train` before they join DDS or write anything.
void CheckLocalRunRoot(const RunConfig& config);

class RunLock {
 public:
  static constexpr std::chrono::seconds kHeartbeatPeriod{2};
  static constexpr std::chrono::seconds kStaleAfter{10};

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
  // Rewrites the record's alive= field every kHeartbeatPeriod until stopped.
  class Heartbeat {
   public:
    Heartbeat(int fd, long offset);
    ~Heartbeat();  // stops the thread, then writes alive=0 (released)

   private:
    void Write(long long value) const;
    const int fd_;
    const long offset_;
    std::mutex mu_;
    std::condition_variable cv_;
    bool stop_ = false;
    std::thread thread_;
  };

  RunLock(int fd, std::string path, std::string previous, long alive_offset);
  void Release();

  int fd_ = -1;
  std::string path_;
  std::string previous_incarnation_;
  std::unique_ptr<Heartbeat> heartbeat_;
};

}  // namespace softarm::services

#endif  // SOFTARM_SERVICES_COMMON_RUN_LOCK_H_

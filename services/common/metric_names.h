// Names on the metrics topic (proto::Metrics), shared by the services that write them
// (learner, worker, evaluator, rig) and the tools that read them (`softarm watch`, `softarm
// train`, the run monitor's metrics log), so a rename cannot split writer and reader.
//
// Contract: pure constants, nothing blocks or fails. The strings are wire format:
// changing one breaks dashboards and logs of older runs, so they only ever get added.
// Each constant converts to std::string and std::string_view alike.
#ifndef SOFTARM_SERVICES_COMMON_METRIC_NAMES_H_
#define SOFTARM_SERVICES_COMMON_METRIC_NAMES_H_

namespace softarm::services::metric {

// Metrics.role of each service.
inline constexpr char kRoleLearner[] = "learner";
inline constexpr char kRoleWorker[] = "worker";
inline constexpr char kRoleEvaluator[] = "evaluator";
inline constexpr char kRoleRig[] = "rig";

// Every service.
inline constexpr char kHealthy[] = "healthy";

// Learner.
inline constexpr char kUpdates[] = "updates";
inline constexpr char kSkippedUpdates[] = "skipped_updates";
inline constexpr char kInserted[] = "inserted";
inline constexpr char kWeightsPublished[] = "weights_published";
inline constexpr char kBadBatches[] = "bad_batches";
// Batches refused as copies of ones this learner already took (same worker, worker
// incarnation and seq: a writer's retained history handed over again after a partition;
// agent::BatchLedger). Neither inserted, nor counted in batches_taken, nor acked.
inline constexpr char kDuplicateBatches[] = "duplicate_batches";
// Checkpoint writes that failed (disk full, permissions); the updates of the last one
// written.
inline constexpr char kCheckpointFailures[] = "checkpoint_failures";
inline constexpr char kLastCheckpointUpdates[] = "last_checkpoint_updates";
inline constexpr char kUpdatesPerS[] = "updates_per_s";
inline constexpr char kInsertsPerS[] = "inserts_per_s";
inline constexpr char kReplaySize[] = "replay_size";
inline constexpr char kSamplesPerInsert[] = "samples_per_insert";
inline constexpr char kSamplesPerInsertTarget[] = "samples_per_insert_target";
inline constexpr char kCriticLoss[] = "critic_loss";
inline constexpr char kActorLoss[] = "actor_loss";
inline constexpr char kTeacherLoss[] = "teacher_loss";
inline constexpr char kMeanQ[] = "mean_q";
inline constexpr char kPolicyLag[] = "policy_lag";
inline constexpr char kLiveWorkers[] = "live_workers";
inline constexpr char kPendingBatches[] = "pending_batches";
inline constexpr char kTransitionsGaps[] = "transitions_gaps";
inline constexpr char kTransitionsMissing[] = "transitions_missing";
// Followed by a worker id ("batches_taken.worker-1"): batches of that worker taken from
// the transitions topic by this learner process (inserted or dropped), to compare with
// the worker's own batches_published (tests/net).
inline constexpr char kBatchesTakenPrefix[] = "batches_taken.";
// Followed by wire::RejectReasonName(reason), one counter per reason.
inline constexpr char kRejectedPrefix[] = "rejected_";

// Worker.
inline constexpr char kEnvSteps[] = "env_steps";
inline constexpr char kEpisodes[] = "episodes";
inline constexpr char kSuccesses[] = "successes";
inline constexpr char kTransitionsPublished[] = "transitions_published";
// Transition batches this worker process handed to DDS (its envelope seq 1..N).
inline constexpr char kBatchesPublished[] = "batches_published";
inline constexpr char kPublishRetries[] = "publish_retries";
inline constexpr char kCreditWaits[] = "credit_waits";
inline constexpr char kCreditTimeouts[] = "credit_timeouts";
inline constexpr char kCreditWriteOffs[] = "credit_write_offs";
inline constexpr char kBatchesInFlight[] = "batches_in_flight";
// The credit window's measure (worker.max_transitions_in_flight): transitions published
// that the learner has not taken.
inline constexpr char kTransitionsInFlight[] = "transitions_in_flight";
// Flushes split into several batches of at most worker.batch_transitions (a burst).
inline constexpr char kSplitBursts[] = "split_bursts";
// Transitions writers created anew to follow a successor learner (WorkerApp::RenewWriter).
inline constexpr char kWritersRenewed[] = "writers_renewed";
inline constexpr char kBadWeights[] = "bad_weights";  // also the evaluator's
inline constexpr char kEnvStepsPerS[] = "env_steps_per_s";
inline constexpr char kPolicyVersion[] = "policy_version";
inline constexpr char kSuccessRate[] = "success_rate";
inline constexpr char kMeanReturn[] = "mean_return";
inline constexpr char kMeanFinalDistanceMm[] = "mean_final_distance_mm";
// Seconds since the episodes behind success_rate, mean_return and mean_final_distance_mm
// ended: those show the last window in which episodes ended, not 0 for a window without.
inline constexpr char kEpisodeStatsAgeS[] = "episode_stats_age_s";
// Share of the last metrics window a worker stood waiting for the learner (credit, a
// publish under back-pressure): the rate limiter holding it, not a stall.
inline constexpr char kWaitingFraction[] = "waiting_fraction";
inline constexpr char kNoiseStd[] = "noise_std";

// Evaluator.
inline constexpr char kEvaluated[] = "evaluated";
inline constexpr char kWeightsReceived[] = "weights_received";
inline constexpr char kBestScore[] = "best_score";
inline constexpr char kBestVersion[] = "best_version";
// Best-policy writes that failed.
inline constexpr char kBestWriteFailures[] = "best_write_failures";
// Weights messages ignored because they came from a learner other than the one followed
// (services/common/incarnation.h).
inline constexpr char kForeignWeights[] = "foreign_weights";
inline constexpr char kLastEvalS[] = "last_eval_s";
inline constexpr char kUptimeS[] = "uptime_s";

// Rig (softarm-rig, docs/rig.md): proto::RigCounters as counters, and its loop's health.
inline constexpr char kRigSteps[] = "rig_steps";
inline constexpr char kRigClamped[] = "rig_clamped";
inline constexpr char kRigRateLimited[] = "rig_rate_limited";
inline constexpr char kRigWatchdogTrips[] = "rig_watchdog_trips";
inline constexpr char kRigEstops[] = "rig_estops";
inline constexpr char kRigStaleMeasurements[] = "rig_stale_measurements";
inline constexpr char kRigDriverFaults[] = "rig_driver_faults";
// Commands refused: another client active, e-stop latched, out of order, or malformed
// (the wire's rejects, also counted alone in rig_rejected_commands).
inline constexpr char kRigRefusedCommands[] = "rig_refused_commands";
inline constexpr char kRigRejectedCommands[] = "rig_rejected_commands";
// RigControls the wire refused (unknown action, forged, oversized reason).
inline constexpr char kRigRejectedControls[] = "rig_rejected_controls";
// Control steps that began more than one step late (realtime pacing only).
inline constexpr char kRigOverruns[] = "rig_overruns";
// RigState.Status as a number: 1 ACTIVE, 2 HOLDING, 3 ESTOPPED, 4 FAULT.
inline constexpr char kRigStatus[] = "rig_status";
// Lateness of the control steps' starts over the last metrics period, ms (realtime).
inline constexpr char kRigJitterP50Ms[] = "rig_jitter_p50_ms";
inline constexpr char kRigJitterP99Ms[] = "rig_jitter_p99_ms";
inline constexpr char kRigJitterMaxMs[] = "rig_jitter_max_ms";
// Driver round trip of the last step, ms.
inline constexpr char kRigDriverLatencyMs[] = "rig_driver_latency_ms";

}  // namespace softarm::services::metric

#endif  // SOFTARM_SERVICES_COMMON_METRIC_NAMES_H_

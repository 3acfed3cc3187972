#!/usr/bin/env bash
# Fault tolerance of `softarm train`: SIGKILL a worker (restarted, acts with current
# weights), SIGKILL the learner (resumes from its checkpoint, loses at most one
# checkpoint period of updates, workers carry on), restart the evaluator (the best policy
# survives and is still served).
#
# usage: fault_e2e.sh BIN_DIR [extra softarm train flags...]
set -euo pipefail
bin=$1
shift
work=$(mktemp -d /tmp/softarm_fault_XXXXXX)
run_id="fault_$$"
ckpt_every=1000
common=(--run.id "$run_id" --transport.loopback_only true)
cleanup() {
  if [[ -n "${train_pid:-}" ]] && kill -0 "$train_pid" 2>/dev/null; then
    kill -INT "$train_pid" 2>/dev/null || true
    wait "$train_pid" 2>/dev/null || true
  fi
  [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT
logs="$work/runs/$run_id/logs"
fail() {
  echo "FAIL: $*"
  echo "--- train output"; tail -n 30 "$work/train.out" || true
  for f in "$logs"/*.log; do echo "--- $f"; tail -n 15 "$f"; done
  exit 1
}
snapshot() { "$bin/softarm" watch --once --json 3 "${common[@]}" 2>/dev/null || true; }
counter() {  # counter SNAPSHOT SOURCE NAME
  sed -n "s/.*\"source\":\"$2\"[^}]*\"counters\":{[^}]*\"$3\":\([0-9]*\).*/\1/p" <<<"$1"
}
gauge() {  # gauge SNAPSHOT SOURCE NAME
  sed -n "s/.*\"source\":\"$2\"[^}]*}[^}]*\"gauges\":{[^}]*\"$3\":\([0-9.e+-]*\).*/\1/p" <<<"$1"
}
wait_for() {  # wait_for SECONDS DESCRIPTION COMMAND...
  local limit=$1 what=$2
  shift 2
  local end=$((SECONDS + limit))
  until "$@"; do
    ((SECONDS < end)) || fail "timed out waiting for: $what"
    sleep 1
  done
}
pid_of() { pgrep -f -- "$1.*runs/$run_id/config.txt" | head -n 1; }

"$bin/softarm" train "${common[@]}" --run.root "$work/runs" --train.workers 2 \
  --train.budget_env_steps 0 --train.budget_seconds 0 --train.stop_at_paper_bars false \
  --train.stop_at_precision_goal false \
  --learner.checkpoint_every_updates $ckpt_every --learner.checkpoint_every_s 100000 \
  --evaluator.every_kth 8 --no-plots "$@" >"$work/train.out" 2>&1 &
train_pid=$!

has_checkpoint() { ls "$work/runs/$run_id/checkpoints"/learner-*.ckpt >/dev/null 2>&1 &&
  grep -q 'checkpoint learner-0000000' "$logs/learner.log" && [[ -f "$work/runs/$run_id/best_policy.pb" ]]; }
wait_for 300 "a learner checkpoint and a best policy" has_checkpoint

# 1. SIGKILL a worker: the supervisor restarts it and it acts with current weights.
kill -KILL "$(pid_of 'softarm-worker --config')" 2>/dev/null || kill -KILL "$(pid_of softarm-worker)"
wait_for 60 "a worker restart" grep -q 'worker-[01] restarted' "$work/train.out"
worker_back() {
  local s v
  s=$(snapshot)
  v=$(gauge "$s" worker-0 policy_version)
  v2=$(gauge "$s" worker-1 policy_version)
  [[ -n "$v" && -n "$v2" ]] && awk -v a="$v" -v b="$v2" 'BEGIN{exit !(a > 1 && b > 1)}'
}
wait_for 60 "both workers acting with learned weights" worker_back
echo "ok: worker killed, restarted, acting with current weights"

# 2. SIGKILL the learner: it resumes from its newest checkpoint.
learner_seen() {
  snap=$(snapshot)
  before=$(counter "$snap" learner updates)
  [[ -n "$before" ]]
}
wait_for 30 "learner metrics" learner_seen  # best effort at 1 Hz: a snapshot may miss it
steps_before=$(sed -n 's/.*"env_steps":\([0-9]*\),"processes".*/\1/p' <<<"$snap")
kill -KILL "$(pid_of softarm-learner)"
wait_for 60 "the learner restart" grep -q 'learner restarted' "$work/train.out"
wait_for 60 "the learner resuming" grep -q 'resumed from' "$logs/learner.log"
resumed=$(sed -n 's/.*resumed from .* (\([0-9]*\) updates.*/\1/p' "$logs/learner.log" | tail -n 1)
lost=$((before - resumed))
echo "learner had >= $before updates, resumed at $resumed: lost $lost (checkpoint period $ckpt_every)"
((lost <= ckpt_every + 32)) || fail "lost $lost updates, more than one checkpoint period"
carry_on() {
  local s now
  s=$(snapshot)
  now=$(sed -n 's/.*"env_steps":\([0-9]*\),"processes".*/\1/p' <<<"$s")
  [[ -n "$now" ]] && ((now > steps_before + 10000)) && [[ -n "$(counter "$s" learner updates)" ]] &&
    (($(counter "$s" learner updates) > resumed))
}
wait_for 90 "workers and the resumed learner carrying on" carry_on
echo "ok: learner killed, resumed from its checkpoint, workers carried on"

# 3. Restart the evaluator: the best policy survives and is served.
best_before=$(sed -n 's/.*evaluator: v\([0-9]*\) .*(best)$/\1/p' "$logs/evaluator.log" | tail -n 1)
kill -TERM "$(pid_of softarm-evaluator)"
wait_for 60 "the evaluator restart" grep -q 'evaluator restarted' "$work/train.out"
wait_for 60 "the evaluator keeping its best policy" grep -q 'kept best policy' "$logs/evaluator.log"
kept=$(sed -n 's/.*kept best policy v\([0-9]*\) .*/\1/p' "$logs/evaluator.log" | tail -n 1)
[[ -z "$best_before" || "$kept" -ge "$best_before" ]] || fail "kept v$kept, had best v$best_before"
"$bin/softarm" pull --out "$work/best.pb" "${common[@]}" >"$work/pull.out" || fail "pull after restart"
version=$(sed -n 's/^version=//p' "$work/pull.out")
((version >= kept)) || fail "pulled v$version, expected >= v$kept"
echo "ok: evaluator restarted, best policy v$kept kept and served (pulled v$version)"

kill -INT "$train_pid"
wait "$train_pid" && rc=0 || rc=$?
train_pid=
# Stopped by the user: result=stopped, exit 130 (docs/operations.md).
[[ $rc -eq 130 ]] || fail "softarm train exited $rc after SIGINT, not 130"
grep -q '^result=stopped' "$work/train.out" || fail "no result=stopped after SIGINT"
restarts=$(sed -n 's/^restarts=//p' "$work/train.out")
((restarts >= 3)) || fail "expected >= 3 restarts, saw $restarts"
echo "PASS: fault tolerance ($restarts restarts)"

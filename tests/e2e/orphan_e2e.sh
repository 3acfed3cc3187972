#!/usr/bin/env bash
# A `softarm train` killed outright (SIGKILL: no chance to stop its children) must not
# leave its learner, workers and evaluator running: they get SIGTERM from the kernel
# (PR_SET_PDEATHSIG) and stop, the learner with its final checkpoint.
#
# usage: orphan_e2e.sh BIN_DIR
set -euo pipefail
bin=$1
work=$(mktemp -d /tmp/softarm_orphan_XXXXXX)
run_id="orphan_$$"
cleanup() {
  pkill -KILL -f -- "$work/runs/$run_id/config.txt" 2>/dev/null || true
  [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  pgrep -af -- "$work/runs/$run_id/config.txt" || true
  exit 1
}
children() { pgrep -f -- "$work/runs/$run_id/config.txt" | wc -l; }

"$bin/softarm" train --run.id "$run_id" --run.root "$work/runs" --train.workers 2 \
  --train.budget_seconds 120 --train.stop_at_paper_bars false --train.stop_at_precision_goal false --no-plots --quiet \
  >"$work/train.out" 2>&1 &
train_pid=$!
for _ in $(seq 100); do
  (($(children) >= 4)) && break
  sleep 0.1
done
(($(children) >= 4)) || fail "the run never had its 4 children ($(children))"
sleep 2  # let them join DDS and start working
kill -KILL "$train_pid"
wait "$train_pid" 2>/dev/null || true
for _ in $(seq 150); do
  (($(children) == 0)) && break
  sleep 0.1
done
(($(children) == 0)) || fail "$(children) children still running 15 s after SIGKILL of softarm train"
# Stopped by SIGTERM, not killed: the learner wrote its final checkpoint on the way out
# (the periodic one is 30 s away).
ls "$work/runs/$run_id/checkpoints/"learner-*.ckpt >/dev/null 2>&1 ||
  fail "no checkpoint: the learner did not shut down cleanly"
echo "ok: all children of the killed supervisor stopped"

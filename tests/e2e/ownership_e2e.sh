#!/usr/bin/env bash
# One learner and one evaluator per run, on real processes over loopback DDS (the
# issue's probes): a second learner and a second `softarm train` of a running run refuse
# to start naming the holder; a stray evaluator on the run id (its own run folder) makes
# `softarm pull` refuse to choose and `softarm watch` show a conflict, and does not make
# `softarm train` stop; Ctrl-C then ends the run with result=stopped and exit 130.
#
# usage: ownership_e2e.sh BIN_DIR
set -euo pipefail
bin=$1
work=$(mktemp -d /tmp/softarm_owner_XXXXXX)
run_id="owner_$$"
run_dir="$work/runs/$run_id"
common=(--run.id "$run_id" --transport.loopback_only true)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  echo "--- train output"; tail -n 30 "$work/train.out" || true
  for f in "$run_dir"/logs/*.log "$work"/*.log; do [[ -f $f ]] && { echo "--- $f"; tail -n 15 "$f"; }; done
  exit 1
}

"$bin/softarm" train "${common[@]}" --run.root "$work/runs" --train.workers 1 \
  --train.budget_seconds 300 --train.stop_at_paper_bars false --train.stop_at_precision_goal false \
  --no-plots --quiet \
  >"$work/train.out" 2>&1 &
train_pid=$!
pids+=("$train_pid")
for _ in $(seq 200); do
  grep -q "holds .*learner.lock" "$run_dir/logs/learner.log" 2>/dev/null &&
    grep -q "holds .*evaluator.lock" "$run_dir/logs/evaluator.log" 2>/dev/null && break
  sleep 0.1
done
grep -q "holds" "$run_dir/logs/learner.log" || fail "the learner never took the run's lock"

# A second learner of the run: refused at once, naming the holder.
set +e
timeout 30 "$bin/softarm-learner" --config "$run_dir/config.txt" >"$work/second_learner.log" 2>&1
rc=$?
set -e
((rc != 0 && rc != 124)) || fail "a second learner started (exit $rc)"
grep -q "already running" "$work/second_learner.log" || fail "no 'already running' message"
grep -q "pid=" "$work/second_learner.log" || fail "the message does not name the holder's pid"

# A learner of the run id with its own run folder (as on another host: the lock cannot
# see it): it hears the running learner announce itself and steps down (exit 3) within
# seconds, naming the holder, before it took or published anything.
holder_pid=$(sed -n 's/.*learner: learner pid \([0-9]*\) on .* holds .*/\1/p' "$run_dir/logs/learner.log" | head -n 1)
set +e
t0=$SECONDS
timeout 30 "$bin/softarm-learner" --config "$run_dir/config.txt" --run.root "$work/elsewhere" \
  >"$work/elsewhere_learner.log" 2>&1
rc=$?
set -e
((rc == 3)) || fail "a learner of the run elsewhere exited $rc, not 3 (stepping down)"
((SECONDS - t0 <= 10)) || fail "the learner elsewhere took $((SECONDS - t0)) s to step down"
grep -q "is held by learner pid $holder_pid " "$work/elsewhere_learner.log" ||
  fail "the learner elsewhere does not name the holder (pid $holder_pid): $(tail -n 3 "$work/elsewhere_learner.log")"
[[ ! -d "$work/elsewhere/${run_dir##*/}/checkpoints" ]] ||
  [[ -z $(ls "$work/elsewhere/${run_dir##*/}/checkpoints") ]] ||
  fail "the learner that stepped down wrote a checkpoint"
echo "ok: a learner of the run elsewhere stepped down after $((SECONDS - t0)) s: $(grep -o 'is held by learner pid [0-9]* on [^ ]* (incarnation [0-9a-f]*' "$work/elsewhere_learner.log")"

# A second `softarm train` of the same run: refused before it starts anything.
set +e
"$bin/softarm" train "${common[@]}" --run.root "$work/runs" --quiet >"$work/second_train.log" 2>&1
rc=$?
set -e
((rc == 1)) || fail "a second softarm train of the run exited $rc, not 1"
grep -q "already has a running learner" "$work/second_train.log" || fail "second train: no reason"

# A stray evaluator on the run id, with its own run folder (so no lock stops it).
"$bin/softarm-evaluator" --config "$run_dir/config.txt" --run.root "$work/stray" \
  --evaluator.baseline false >"$work/stray_evaluator.log" 2>&1 &
stray_pid=$!
pids+=("$stray_pid")
# Both evaluators need a best policy to answer with found=true; answering at all is
# enough for pull to see two of them.
sleep 4
set +e
"$bin/softarm" pull "${common[@]}" --out "$work/pulled.pb" --timeout 20 >"$work/pull.log" 2>&1
rc=$?
set -e
((rc == 1)) || fail "pull with two evaluators exited $rc"
grep -q "2 evaluators answered" "$work/pull.log" || fail "pull did not name the two evaluators: $(cat "$work/pull.log")"
[[ ! -e "$work/pulled.pb" ]] || fail "pull wrote a policy although two evaluators answered"

set +e
"$bin/softarm" watch --once 6 "${common[@]}" >"$work/watch.log" 2>&1
rc=$?
set -e
((rc == 1)) || fail "watch --once with a conflict exited $rc"
grep -q "ERROR: conflict: two evaluator processes" "$work/watch.log" || fail "watch shows no conflict: $(cat "$work/watch.log")"
grep -q "conflict: two evaluator" "$work/train.out" || fail "softarm train did not report the conflict"
kill -0 "$train_pid" 2>/dev/null || fail "softarm train stopped because of the stray evaluator"

kill -INT "$stray_pid"
wait "$stray_pid" 2>/dev/null || true
kill -INT "$train_pid"
set +e
wait "$train_pid"
rc=$?
set -e
grep -q "^result=stopped" "$work/train.out" || fail "no result=stopped after Ctrl-C"
((rc == 130)) || fail "Ctrl-C gave exit $rc, not 130"
echo "ok: one learner and one evaluator per run"

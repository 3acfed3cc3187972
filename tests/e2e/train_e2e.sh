#!/usr/bin/env bash
# End-to-end: `softarm train` over loopback DDS with two workers learns the fixed position
# targets; `watch`, `pull` and `play` work against the live run, and `play` reproduces
# the evaluator's report for the pulled policy.
#
# usage: train_e2e.sh BIN_DIR NAME MIN_STEPS MIN_SUCCESS [extra softarm train flags...]
# The run is bounded by env steps (MIN_STEPS over all workers, then the first best report
# at or above MIN_SUCCESS position success), with a wall-clock safety limit only to
# report a hang.
set -euo pipefail
bin=$1 name=$2 min_steps=$3 min_success=$4
shift 4
work=$(mktemp -d "/tmp/softarm_e2e_${name}_XXXXXX")
run_id="e2e_${name}_$$"
common=(--run.id "$run_id" --transport.loopback_only true)
cleanup() {
  if [[ -n "${train_pid:-}" ]] && kill -0 "$train_pid" 2>/dev/null; then
    kill -INT "$train_pid" 2>/dev/null || true
    wait "$train_pid" 2>/dev/null || true
  fi
  [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  echo "--- train output"; tail -n 30 "$work/train.out" || true
  for f in "$work"/runs/"$run_id"/logs/*.log; do echo "--- $f"; tail -n 15 "$f"; done
  exit 1
}

"$bin/softarm" train "${common[@]}" --run.root "$work/runs" --train.workers 2 \
  --train.budget_env_steps $((min_steps * 20)) --train.budget_seconds 0 \
  --train.stop_at_paper_bars false --train.stop_at_precision_goal false --no-plots "$@" \
  >"$work/train.out" 2>&1 &
train_pid=$!

deadline=$((SECONDS + ${E2E_TIMEOUT_S:-900}))
best_success=0 steps=0 seen=""
while :; do
  kill -0 "$train_pid" 2>/dev/null || fail "softarm train exited early"
  ((SECONDS < deadline)) || fail "no learning within the safety limit (steps $steps, best success $best_success)"
  snap=$("$bin/softarm" watch --once --json 3 "${common[@]}" 2>/dev/null || true)
  seen+=$snap  # metrics are best effort at 1 Hz: one snapshot may miss a process
  steps=$(sed -n 's/.*"env_steps":\([0-9]*\),"processes".*/\1/p' <<<"$snap")
  best=$(sed -n 's/.*"best":\({[^}]*}\).*/\1/p' <<<"$snap")
  best_success=$(sed -n 's/.*"position_success_rate":\([0-9.e+-]*\).*/\1/p' <<<"$best")
  steps=${steps:-0} best_success=${best_success:-0}
  echo "progress: env_steps=$steps best_position_success=$best_success"
  if ((steps >= min_steps)) && awk -v a="$best_success" -v b="$min_success" 'BEGIN{exit !(a >= b)}'; then
    break
  fi
  sleep 3
done

# watch showed every process of the run (over the snapshots taken).
for who in learner evaluator worker-0 worker-1; do
  grep -q "\"source\":\"$who\"" <<<"$seen" || fail "watch never showed $who"
done

# pull the best policy from the live evaluator.
"$bin/softarm" pull --out "$work/best.pb" "${common[@]}" >"$work/pull.out" || fail "pull failed"
cat "$work/pull.out"
reported=$(sed -n 's/^task_paper_a_steady_state_mm=//p' "$work/pull.out")
[[ -n "$reported" ]] || fail "pull printed no paper_a steady-state error"

# play reproduces the evaluator's figure: mean error over the last 50 of 200 steps.
"$bin/softarm" play --policy "$work/best.pb" --target 162 72 307 --steps 200 >"$work/play.csv" \
  2>"$work/play.err" || fail "play failed: $(cat "$work/play.err")"
head -n 1 "$work/play.csv" | grep -qx 'step,l1,l2,l3,l4,l5,l6,x,y,z,target_x,target_y,target_z,error,c1,c2,c3,c4,c5,c6' ||
  fail "play header"
[[ $(($(wc -l <"$work/play.csv") - 1)) -eq 200 ]] || fail "play rows"
played=$(awk -F, 'NR>151 {s+=$14; n++} END {printf "%.9g", s/n}' "$work/play.csv")
echo "steady-state paper_a: evaluator $reported mm, play $played mm"
# Same policy, model and task; only float rounding may differ: the evaluator runs the
# actor on a batch of 26 tasks, play on one (a different GEMM path), and the CSV has 6
# decimals. Observed differences are ~3e-6 mm.
awk -v a="$reported" -v b="$played" 'BEGIN{d=a-b; if (d<0) d=-d; exit !(d <= 1e-4)}' ||
  fail "play ($played) does not match the evaluator's report ($reported)"

kill -INT "$train_pid"
wait "$train_pid" && rc=0 || rc=$?
train_pid=
# Stopped by the user: result=stopped, exit 130 (docs/operations.md).
[[ $rc -eq 130 ]] || fail "softarm train exited $rc after SIGINT, not 130"
grep -q '^result=stopped' "$work/train.out" || fail "no result=stopped after SIGINT"
grep -q '^best_policy=' "$work/train.out" || fail "train did not print where the best policy is"
echo "PASS: $name reached best position success $best_success after $steps env steps"

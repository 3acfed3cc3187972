#!/usr/bin/env bash
# End-to-end DDS Security on one vendor (or mixed): `softarm security init`, then a
# secure `softarm train` whose processes each use their role's identity. While it runs:
# weights reach the workers (their policy_version rises) and transitions reach the
# learner (inserted rises), as seen by a secure operator `watch`; a secure `pull`
# works; `pull` without security, with another CA's operator or with an expired
# identity fails within its timeout; a plain `watch` sees nobody. Bad security input is
# exit 2 before anything starts. Learning is not required.
#
# usage: secure_e2e.sh BIN_DIR NAME [extra softarm train flags...]
set -euo pipefail
bin=$1 name=$2
shift 2
work=$(mktemp -d "/tmp/softarm_sec_${name}_XXXXXX")
run_id="sec_${name}_$$"
# Extra flags (the vendor) apply to every command: secure runs use one vendor.
base=(--run.id "$run_id" --transport.loopback_only true)
common=("${base[@]}" "$@")
sec=(--security.enabled true --security.dir "$work/pki")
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
  echo "--- train output"; tail -n 30 "$work/train.out" 2>/dev/null || true
  for f in "$work"/runs/"$run_id"/logs/*.log; do [[ -f $f ]] && { echo "--- $f"; tail -n 15 "$f"; }; done
  exit 1
}
expect_rc() {  # expected-rc description command...
  local want=$1 what=$2; shift 2
  local rc=0
  "$@" >"$work/cmd.out" 2>&1 || rc=$?
  [[ $rc == "$want" ]] || { cat "$work/cmd.out"; fail "$what: exit $rc, expected $want"; }
}

# Material: 3 worker identities (worker-2 expired), and a second, foreign CA.
"$bin/softarm" security init --dir "$work/pki" --workers 3 --expired worker-2 >/dev/null
"$bin/softarm" security init --dir "$work/foreign" --workers 1 >/dev/null
expect_rc 2 "init into a non-empty folder" "$bin/softarm" security init --dir "$work/pki"

# Bad input: exit 2 naming the key, nothing started.
expect_rc 2 "train --security missing dir" "$bin/softarm" train "${common[@]}" \
  --run.root "$work/runs_bad" --security "$work/nope" --no-plots
grep -q "security.dir" "$work/cmd.out" || fail "missing dir: message does not name security.dir"
[[ ! -e "$work/runs_bad" ]] || fail "a refused train wrote files"
expect_rc 2 "train with more workers than identities" "$bin/softarm" train "${common[@]}" \
  --run.root "$work/runs_bad" --security "$work/pki" --train.workers 4 --no-plots
grep -q "worker-3" "$work/cmd.out" || fail "missing identity: message does not name worker-3"
expect_rc 2 "secure run with mixed vendors" "$bin/softarm" train "${base[@]}" \
  --run.root "$work/runs_bad" --security "$work/pki" --transport.dds fastdds \
  --train.worker_dds cyclonedds --no-plots
grep -q "train.worker_dds" "$work/cmd.out" || fail "mixed vendors: message does not name train.worker_dds"
expect_rc 2 "learner with security but no files" "$bin/softarm-learner" "${common[@]}" \
  --security.enabled true
grep -q "security.dir" "$work/cmd.out" || fail "learner: message does not name security.dir"
chmod 000 "$work/pki/learner/key.pem"
if [[ $(id -u) != 0 ]]; then  # root reads anything
  expect_rc 2 "unreadable key" "$bin/softarm-learner" "${common[@]}" "${sec[@]}"
fi
chmod 600 "$work/pki/learner/key.pem"

"$bin/softarm" train "${common[@]}" --run.root "$work/runs" --train.workers 2 \
  --security "$work/pki" --train.budget_env_steps 0 --train.budget_seconds 240 \
  --train.stop_at_paper_bars false --train.stop_at_precision_goal false --no-plots \
  >"$work/train.out" 2>&1 &
train_pid=$!

# Weights and transitions flow: the run's own monitor (the operator identity) logs every
# process's metrics to metrics.jsonl: the learner's inserted transitions and the
# workers' policy_version (weights they act with) must both rise above 0.
log="$work/runs/$run_id/metrics.jsonl"
deadline=$((SECONDS + 200))
inserted=0 version=0
while :; do
  kill -0 "$train_pid" 2>/dev/null || fail "softarm train exited early"
  ((SECONDS < deadline)) || fail "no secure data flow (inserted $inserted, worker policy_version $version)"
  if [[ -f $log ]]; then
    inserted=$( (grep '"source":"learner"' "$log" || true) | (grep -o '"inserted":[0-9]*' || true) |
      cut -d: -f2 | sort -n | tail -n 1)
    version=$( (grep '"role":"worker"' "$log" || true) | (grep -o '"policy_version":[0-9]*' || true) |
      cut -d: -f2 | sort -n | tail -n 1)
  fi
  inserted=${inserted:-0} version=${version:-0}
  echo "secure progress: learner inserted=$inserted, worker policy_version=$version"
  ((inserted > 0 && version > 0)) && [[ -f "$work/runs/$run_id/best_policy.pb" ]] && break
  sleep 3
done
# A secure watch (operator) sees the run.
expect_rc 0 "secure watch" "$bin/softarm" watch --once --json 8 "${common[@]}" "${sec[@]}"

# A secure operator pulls the best policy.
expect_rc 0 "secure pull" "$bin/softarm" pull --out "$work/best.pb" --timeout 20 "${common[@]}" "${sec[@]}"
[[ -s "$work/best.pb" ]] || fail "secure pull wrote no policy"

# Outsiders: no security, another CA, an expired identity. Each fails, bounded by --timeout.
start=$SECONDS
expect_rc 1 "pull without security" "$bin/softarm" pull --out "$work/x1.pb" --timeout 8 "${common[@]}"
((SECONDS - start < 30)) || fail "pull without security took $((SECONDS - start)) s"
[[ ! -e "$work/x1.pb" ]] || fail "pull without security wrote a policy"
expect_rc 1 "pull with another CA" "$bin/softarm" pull --out "$work/x2.pb" --timeout 8 \
  "${common[@]}" --security.enabled true --security.dir "$work/foreign"
[[ ! -e "$work/x2.pb" ]] || fail "pull with another CA wrote a policy"
expect_rc 1 "pull with an expired identity" "$bin/softarm" pull --out "$work/x3.pb" --timeout 8 \
  "${common[@]}" "${sec[@]}" --security.identity worker-2
grep -qi "security" "$work/cmd.out" || fail "expired identity: message does not mention security"
expect_rc 1 "watch without security" "$bin/softarm" watch --once --json 4 "${common[@]}"

kill -INT "$train_pid"
wait "$train_pid" && rc=0 || rc=$?
train_pid=""
# Stopped by Ctrl-C: result=stopped, exit 130 (the outcome convention of docs/security.md).
[[ $rc == 130 ]] || fail "secure train stopped by SIGINT exited $rc, expected 130"
grep -q '^result=stopped' "$work/train.out" || fail "secure train did not report result=stopped"
grep -q '^best_policy=/' "$work/train.out" || fail "secure train has no best policy"
# The run's own monitor (operator identity) heard every process.
for who in learner evaluator worker-0 worker-1; do
  grep -q "\"source\":\"$who\"" "$work/runs/$run_id/metrics.jsonl" ||
    fail "the secure monitor never heard $who"
done
echo "PASS: secure run $name"

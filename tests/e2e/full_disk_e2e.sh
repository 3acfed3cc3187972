#!/usr/bin/env bash
# The issue's probe: on a full disk (a 200 KB tmpfs as run root) `softarm train` exited 0
# with result=budget although no checkpoint was ever written. It must end result=failed,
# exit 1, say which writes failed, and retry with a backoff (not a hot loop).
#
# Needs root and mount(2); otherwise the test reports itself skipped (exit 77).
# usage: full_disk_e2e.sh BIN_DIR
set -euo pipefail
bin=$1
work=$(mktemp -d /tmp/softarm_fulldisk_XXXXXX)
root="$work/runs"
mkdir -p "$root"
mounted=0
cleanup() {
  if ((mounted)); then umount "$root" 2>/dev/null || umount -l "$root" 2>/dev/null || true; fi
  [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT
if [[ $(id -u) -ne 0 ]] || ! mount -t tmpfs -o size=200k tmpfs "$root" 2>"$work/mount.err"; then
  echo "SKIPPED: cannot mount a tmpfs (needs root and mount permission): $(cat "$work/mount.err" 2>/dev/null)"
  exit 77
fi
mounted=1
fail() {
  echo "FAIL: $*"
  cat "$work/train.out" || true
  exit 1
}

set +e
timeout 120 "$bin/softarm" train --run.id full_disk --run.root "$root" --train.workers 1 \
  --train.budget_seconds 25 --train.stop_at_paper_bars false --learner.checkpoint_every_s 1 \
  --no-plots --quiet >"$work/train.out" 2>&1
rc=$?
set -e
((rc != 124)) || fail "softarm train hung"
((rc == 1)) || fail "softarm train on a full disk exited $rc, not 1"
grep -q "^result=failed" "$work/train.out" || fail "no result=failed"
grep -q "^result=budget" "$work/train.out" && fail "result=budget on a full disk"
grep -q "^failure=" "$work/train.out" || fail "the summary does not say what failed"
grep -Eq "^failure=.*(checkpoint|best policy)" "$work/train.out" ||
  fail "the summary names neither the checkpoint nor the best policy"
# What the summary calls the best policy is on disk, or it says there is none.
best=$(sed -n 's/^best_policy=//p' "$work/train.out")
[[ "$best" == "(none)" || -f "$best" ]] || fail "best_policy=$best is not on disk"
# Bounded retries: with checkpoints due every second for 25 s a hot loop made ~100
# attempts; the backoff (1 s doubling to 60 s) allows a handful.
log="$root/full_disk/logs/learner.log"
if [[ -f "$log" ]]; then
  attempts=$(grep -c "checkpoint .* failed" "$log" || true)
  ((attempts <= 12)) || fail "$attempts checkpoint attempts in 25 s: not a bounded retry"
fi
echo "ok: a full disk ends result=failed with exit 1"

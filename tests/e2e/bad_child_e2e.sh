#!/usr/bin/env bash
# A child that exits 2 (bad configuration) is not restarted: the same configuration
# would fail the same way, and restarting only crash-loops. `softarm train` ends at once
# with result=failed, exit 1, restarts=0 and the reason.
#
# The learner is replaced by a script that exits 2 (softarm train finds its children next
# to itself, so a copy of the binary in a folder of our own picks it up).
# usage: bad_child_e2e.sh BIN_DIR
set -euo pipefail
bin=$1
work=$(mktemp -d /tmp/softarm_badchild_XXXXXX)
trap '[[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"' EXIT
mkdir -p "$work/bin"
cp "$bin/softarm" "$bin/softarm-worker" "$bin/softarm-evaluator" "$work/bin/"
printf '#!/bin/sh\necho "softarm-learner: configuration error: learner.fake: refused" >&2\nexit 2\n' \
  >"$work/bin/softarm-learner"
chmod +x "$work/bin/softarm-learner"
fail() {
  echo "FAIL: $*"
  cat "$work/train.out" || true
  exit 1
}
set +e
timeout 60 "$work/bin/softarm" train --run.id bad_child --run.root "$work/runs" \
  --train.workers 1 --train.budget_seconds 40 --no-plots --quiet >"$work/train.out" 2>&1
rc=$?
set -e
((rc == 1)) || fail "exit $rc, not 1"
grep -q "^result=failed" "$work/train.out" || fail "no result=failed"
grep -q "^restarts=0" "$work/train.out" || fail "the learner was restarted"
grep -q "bad configuration" "$work/train.out" || fail "the reason is not given"
echo "ok: a child with a bad configuration is not restarted"

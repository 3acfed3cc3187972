#!/usr/bin/env bash
# Two hosts pointing at one runs folder (docs/operations.md "Several hosts"), with real
# learners. The second host is a UTS namespace with another host name; the "shared"
# folder is a FUSE view (bindfs) of the first host's folder: a FUSE or network
# filesystem's locks need not reach the other side, which is what makes sharing unsafe,
# and bindfs (without --enable-lock-forwarding) shows exactly that.
#
# - a learner whose run.root is on FUSE is refused before it joins DDS (exit 2, naming
#   run.root);
# - with run.allow_network_root true it gets past that, finds the lock free (the FUSE
#   view's flock does not reach the other learner's) and is refused by the record's
#   heartbeat: exit 1, naming the other host; also from the same host name (the holder's
#   pid is running);
# - once the first learner stops (SIGTERM: the record is marked released) the second
#   starts at once.
#
# usage: shared_root_e2e.sh BIN_DIR. Exit 0 passed, 1 failed, 77 skipped (not root, no
# unshare, no bindfs or FUSE; the reason is printed).
set -euo pipefail
bin=$1
skip() {
  echo "SKIP: $*"
  exit 77
}
[[ $(id -u) -eq 0 ]] || skip "needs root (unshare --uts, a FUSE mount)"
command -v unshare >/dev/null || skip "no unshare (util-linux)"
command -v bindfs >/dev/null || skip "no bindfs (Debian package bindfs, deploy/setup)"
[[ -e /dev/fuse ]] || skip "no /dev/fuse"

work=$(mktemp -d /tmp/softarm_shared_XXXXXX)
run_id="shared_$$"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  mountpoint -q "$work/fuse" && umount "$work/fuse"
  [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$work"/*.log; do [[ -f $f ]] && { echo "--- $f"; tail -n 12 "$f"; }; done
  exit 1
}
mkdir -p "$work/disk/runs" "$work/fuse"
bindfs "$work/disk" "$work/fuse" || skip "bindfs cannot mount here (FUSE refused)"
fs=$(stat -f -c %T "$work/fuse")
echo "shared: $work/fuse is a $fs view of $work/disk"

common=(--run.id "$run_id" --transport.loopback_only true --transport.domain_id $(($$ % 200 + 20)))
# on_host NAME CMD...: CMD with host name NAME (a UTS namespace of its own), in the
# foreground. start_on_host NAME LOG CMD...: the same in the background, its pid (CMD's:
# unshare and sh exec it) in started_pid and in pids.
on_host() {
  local name=$1
  shift
  unshare --uts -- sh -c 'hostname "$0" && exec "$@"' "$name" "$@"
}
start_on_host() {
  local name=$1 log=$2
  shift 2
  unshare --uts -- sh -c 'hostname "$0" && exec "$@"' "$name" "$@" >"$log" 2>&1 &
  started_pid=$!
  pids+=("$started_pid")
}

start_on_host host-a "$work/learner_a.log" "$bin/softarm-learner" "${common[@]}" \
  --run.root "$work/disk/runs"
pid_a=$started_pid
for _ in $(seq 100); do
  grep -q "holds .*learner.lock" "$work/learner_a.log" 2>/dev/null && break
  sleep 0.1
done
grep -q "holds" "$work/learner_a.log" || fail "the first learner never took the run's lock"
grep -q "^host=host-a" "$work/disk/runs/$run_id/learner.lock" || fail "the lock record does not name host-a"

# 1. run.root on FUSE: refused before anything joins DDS.
set +e
on_host host-b timeout 30 "$bin/softarm-learner" "${common[@]}" --run.root "$work/fuse/runs" \
  >"$work/learner_b_fuse.log" 2>&1
rc=$?
set -e
((rc == 2)) || fail "a learner with run.root on $fs exited $rc, not 2"
grep -q "run.root" "$work/learner_b_fuse.log" || fail "the refusal does not name run.root"
echo "ok: run.root on $fs refused: exit 2: $(head -c 160 "$work/learner_b_fuse.log")..."

# 2. Allowed: the FUSE view's flock does not reach host-a's; the heartbeat refuses it.
for host in host-b host-a; do
  set +e
  on_host "$host" timeout 30 "$bin/softarm-learner" "${common[@]}" --run.root "$work/fuse/runs" \
    --run.allow_network_root true >"$work/learner_$host.log" 2>&1
  rc=$?
  set -e
  ((rc == 1)) || fail "a second learner from $host on the shared folder exited $rc, not 1"
  grep -q "may be running elsewhere" "$work/learner_$host.log" ||
    fail "the second learner from $host was not refused for the live record: $(tail -n 3 "$work/learner_$host.log")"
  grep -q "host=host-a" "$work/learner_$host.log" || fail "the refusal does not name host-a"
  echo "ok: second learner from $host on the shared folder refused (exit 1): the record of host-a is alive"
done
kill -0 "$pid_a" || fail "the first learner died"

# 3. The first learner stops cleanly: the record is released, the second one starts.
kill -TERM "$pid_a"
wait "$pid_a" || fail "the first learner exited $? on SIGTERM"
grep -q "^alive=0*$" "$work/disk/runs/$run_id/learner.lock" || fail "the stopped learner's record is not released"
start_on_host host-b "$work/learner_b_after.log" "$bin/softarm-learner" "${common[@]}" \
  --run.root "$work/fuse/runs" --run.allow_network_root true
pid_b=$started_pid
for _ in $(seq 100); do
  grep -q "holds .*learner.lock" "$work/learner_b_after.log" 2>/dev/null && break
  sleep 0.1
done
grep -q "holds" "$work/learner_b_after.log" || fail "after host-a's learner stopped, host-b's could not start"
grep -q "after incarnation" "$work/learner_b_after.log" || fail "host-b's learner does not name its predecessor"
kill -TERM "$pid_b"
wait "$pid_b" || fail "host-b's learner exited $? on SIGTERM"
echo "ok: after host-a's learner stopped (record released), host-b's started and resumed the run"
echo "PASS: shared runs folder"

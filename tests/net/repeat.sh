#!/usr/bin/env bash
# Runs one tests/net case N times in a row and prints each run's outcome and figures,
# then the distributions: the heal latency of the cut-off worker, each worker's latency
# to act with a restarted learner's weights (per vendor: worker-0 Cyclone DDS, worker-1
# Fast DDS in the faults case), and the failures with their reason.
#
# usage: tests/net/repeat.sh N [BUILD_DIR]   (root; one run at a time, ~5 min each on
#        2 cores: nothing else should load the machine meanwhile)
# Exit 0 when every run passed, 1 otherwise.
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
n=${1:?usage: repeat.sh N [BUILD_DIR]}
build=${2:-$here/../../build}
out=$(mktemp -d /tmp/softarm_net_repeat_XXXXXX)
# The flags of ctest's net.faults_multicast_mixed (tests/net/CMakeLists.txt).
flags=(--env.task.whole_arm false --evaluator.heldout_count 20 --evaluator.sequence_count 0
       --evaluator.tracking_speeds 0.5 --evaluator.workspace_curves 0
       --train.stop_at_precision_goal false --worker.credit_timeout_s 60)
pass=0
for i in $(seq "$n"); do
  log="$out/run_$i.log"
  "$here/net_e2e.sh" "$build/bin" faults "${flags[@]}" >"$log" 2>&1
  rc=$?
  heal=$(sed -n 's/^ok: the cut-off worker acts with current weights \([0-9.]*\)s.*/\1/p' "$log")
  f0=$(sed -n 's/^ok: worker-0 follows the restarted learner: .*latency_s=\([0-9.]*\)/\1/p' "$log")
  f1=$(sed -n 's/^ok: worker-1 follows the restarted learner: .*latency_s=\([0-9.]*\)/\1/p' "$log")
  if ((rc == 0)); then
    pass=$((pass + 1))
    echo "run $i: PASS heal_s=${heal:-?} follow_cyclone_s=${f0:-?} follow_fastdds_s=${f1:-?}"
  else
    echo "run $i: FAIL (rc $rc) $(grep -m1 '^FAIL' "$log")"
  fi
done
dist() {  # dist NAME: min / median / p95 / max of the numbers on stdin
  sort -n | awk -v name="$1" '{v[NR] = $1} END {
    if (!NR) { print name ": none"; exit }
    i = int(0.95 * NR); if (i < 0.95 * NR) i++; p95 = v[i]
    printf "%s: n=%d min %.2f median %.2f p95 %.2f max %.2f s\n", name, NR, v[1],
      v[int((NR + 1) / 2)], p95, v[NR] }'
}
cat "$out"/run_*.log | sed -n 's/^ok: the cut-off worker acts with current weights \([0-9.]*\)s.*/\1/p' | dist heal
cat "$out"/run_*.log | sed -n 's/^ok: worker-0 follows the restarted learner: .*latency_s=\([0-9.]*\)/\1/p' | dist follow_cyclone_worker
cat "$out"/run_*.log | sed -n 's/^ok: worker-1 follows the restarted learner: .*latency_s=\([0-9.]*\)/\1/p' | dist follow_fastdds_worker
echo "passed $pass of $n; logs in $out"
((pass == n))

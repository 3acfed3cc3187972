#!/usr/bin/env bash
# Soak: `softarm train` (one host, loopback DDS, mixed vendors) for SOAK_S seconds while a
# random child (a worker, the learner or the evaluator) is SIGKILLed every
# SOAK_KILL_MIN_S..SOAK_KILL_MAX_S seconds and restarted by train's supervisor. Every
# SOAK_SAMPLE_S it records, per child process: RSS (kB), open file descriptors,
# threads, and the disk used under the run (kB), into <work>/samples.tsv, and prints the
# table at the end.
#
# Pass: every killed child is running again (a new pid of the same program) within 30 s;
# the learner's transitions_gaps and transitions_missing are 0 and its
# duplicate_batches is what the restarts explain (logged, not bounded); the checkpoints
# on disk stay within learner.checkpoints_kept + 1; with SOAK_S >= 1800 the learner's
# RSS at the end is within 10 % of its RSS after 10 minutes (shorter runs print it only);
# train, stopped by SIGINT at the end, exits 130 and leaves a best policy file.
#
# usage: soak.sh BIN_DIR [--key value ...]   (flags go to softarm train)
# env: SOAK_S (600), SOAK_KILL_MIN_S (120), SOAK_KILL_MAX_S (300), SOAK_SAMPLE_S (60),
#      KEEP=1 keeps the work folder. Exit 0 passed, 1 failed.
# Not measured here (issue 30 item 5 asks for more): 3 network-namespace hosts with 5 %
# loss, and DDS matched endpoints per process.
set -euo pipefail
bin=$1
shift
soak_s=${SOAK_S:-600} kill_min=${SOAK_KILL_MIN_S:-120} kill_max=${SOAK_KILL_MAX_S:-300}
sample_s=${SOAK_SAMPLE_S:-60}
work=$(mktemp -d /tmp/softarm_soak_XXXXXX)
run_id="soak_$$"
run_dir="$work/runs/$run_id"
samples="$work/samples.tsv"
train_pid=""
cleanup() {
  [[ -n $train_pid ]] && kill -INT "$train_pid" 2>/dev/null && wait "$train_pid" 2>/dev/null
  [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  tail -n 20 "$work/train.out" || true
  exit 1
}

"$bin/softarm" train --run.id "$run_id" --run.root "$work/runs" --transport.loopback_only true \
  --transport.dds fastdds --train.worker_dds cyclonedds --train.budget_seconds $((soak_s + 600)) \
  --train.stop_at_paper_bars false --train.stop_at_precision_goal false --no-plots --quiet \
  "$@" >"$work/train.out" 2>&1 &
train_pid=$!

children() {  # "pid program" per child of train
  local p
  for p in $(cat /proc/"$train_pid"/task/*/children 2>/dev/null); do
    [[ -r /proc/$p/comm ]] && echo "$p $(cat /proc/"$p"/comm)"
  done
}
sample() {  # appends one line per child: t pid program rss_kb fds threads run_kb
  local t=$1 run_kb pid prog rss fds threads
  run_kb=$(du -sk "$run_dir" 2>/dev/null | cut -f1)
  while read -r pid prog; do
    rss=$(awk '/^VmRSS/ {print $2}' "/proc/$pid/status" 2>/dev/null || echo 0)
    threads=$(awk '/^Threads/ {print $2}' "/proc/$pid/status" 2>/dev/null || echo 0)
    fds=$(ls "/proc/$pid/fd" 2>/dev/null | wc -l)
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$t" "$pid" "$prog" "${rss:-0}" "$fds" "${threads:-0}" \
      "${run_kb:-0}" >>"$samples"
  done < <(children)
}
printf 't_s\tpid\tprogram\trss_kb\tfds\tthreads\trun_kb\n' >"$samples"

for _ in $(seq 300); do
  (($(children | wc -l) >= 4)) && break
  sleep 0.2
done
(($(children | wc -l) >= 4)) || fail "train did not start its children"
start=$SECONDS
next_sample=0
next_kill=$((RANDOM % (kill_max - kill_min + 1) + kill_min))
kills=0
while ((SECONDS - start < soak_s)); do
  t=$((SECONDS - start))
  kill -0 "$train_pid" 2>/dev/null || fail "softarm train exited during the soak"
  if ((t >= next_sample)); then
    sample "$t"
    next_sample=$((next_sample + sample_s))
  fi
  if ((t >= next_kill)); then
    mapfile -t kids < <(children)
    victim=${kids[RANDOM % ${#kids[@]}]}
    vpid=${victim%% *} vprog=${victim#* }
    kill -KILL "$vpid"
    kills=$((kills + 1))
    echo "soak: t=${t}s SIGKILL $vprog (pid $vpid)"
    back=0
    for _ in $(seq 150); do
      if children | awk -v p="$vpid" -v g="$vprog" '$1 != p && $2 == g {f = 1} END {exit !f}'; then
        back=1
        break
      fi
      sleep 0.2
    done
    ((back)) || fail "$vprog (pid $vpid) was not restarted within 30 s"
    echo "soak: $vprog restarted"
    next_kill=$((t + RANDOM % (kill_max - kill_min + 1) + kill_min))
  fi
  sleep 1
done
sample "$((SECONDS - start))"

kill -INT "$train_pid"
set +e
wait "$train_pid"
rc=$?
set -e
train_pid=""
((rc == 130)) || fail "train stopped by SIGINT exited $rc, not 130"
[[ -s $run_dir/best_policy.pb ]] || fail "no best policy file"

last_learner() {  # the learner's last metrics record in metrics.jsonl
  python3 - "$run_dir/metrics.jsonl" "$1" <<'PY'
import json, sys
value = None
for line in open(sys.argv[1], errors="replace"):
    try:
        m = json.loads(line)
    except ValueError:
        continue
    c = m.get("counters", {})
    if m.get("source") == "learner" and sys.argv[2] in c:
        value = c[sys.argv[2]]
print(value if value is not None else -1)
PY
}
gaps=$(last_learner transitions_gaps) missing=$(last_learner transitions_missing)
dups=$(last_learner duplicate_batches)
((gaps == 0 && missing == 0)) || fail "transition gaps: gaps=$gaps missing=$missing"
ckpts=$(ls "$run_dir/checkpoints" | wc -l)
echo "soak: ${soak_s}s, $kills SIGKILLs, gaps=$gaps missing=$missing duplicate_batches=$dups checkpoints_on_disk=$ckpts"
((ckpts <= 3)) || fail "$ckpts checkpoints on disk: the rotation keeps 2 (+1 being written)"

echo "soak: samples (per process; restarted ones appear under their new pid)"
column -t "$samples"
rss_at() {  # rss_at T: the learner's RSS at the first sample at or after T s
  awk -v t="$1" '$3 == "softarm-learner" && $1 >= t {print $4; exit}' "$samples"
}
r10=$(rss_at 600) rend=$(awk '$3 == "softarm-learner" {v = $4} END {print v}' "$samples")
if ((soak_s >= 1800)) && [[ -n $r10 && -n $rend ]]; then
  awk -v a="$r10" -v b="$rend" 'BEGIN {exit !(b <= 1.1 * a)}' ||
    fail "the learner's RSS grew from $r10 kB at 10 min to $rend kB"
fi
echo "soak: learner RSS ${r10:-?} kB at 10 min, ${rend:-?} kB at the end"
echo "PASS: soak"

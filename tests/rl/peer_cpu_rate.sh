#!/usr/bin/env bash
# Runs the PyTorch DDPG peer (/work/shared/bench/torch_ddpg_peer.py) and reports its
# updates per wall-clock second (its own figure) and per CPU second, so it can be set
# beside `softarm bench update`'s updates_per_cpu_s on a machine shared with other work.
# The CPU figure subtracts a near-zero run (interpreter start, torch import, 20 warm-up
# updates) from a timed run.
#   tests/rl/peer_cpu_rate.sh [seconds] [extra peer flags...]
set -euo pipefail
peer=${SOFTARM_TORCH_PEER:-/work/shared/bench/torch_ddpg_peer.py}
seconds=${1:-10}
shift || true
args=(--actor 400,400,400,400 --critic 400,400 --batch 256 --threads 1 "$@")
TIMEFORMAT="%U %S"
run() { { time OPENBLAS_NUM_THREADS=1 /usr/bin/python3 "$peer" "${args[@]}" --seconds "$1" >"$2"; } 2>&1; }
base=$(run 0.001 /dev/null)
timed=$(run "$seconds" /tmp/peer_cpu_rate.$$)
line=$(cat /tmp/peer_cpu_rate.$$)
rm -f /tmp/peer_cpu_rate.$$
rate=$(sed 's/.*peer_updates_per_s=\([0-9.]*\).*/\1/' <<<"$line")
/usr/bin/python3 - "$base" "$timed" "$rate" "$seconds" <<'PY'
import sys
(u0, s0), (u1, s1) = (map(float, a.split()) for a in sys.argv[1:3])
rate, seconds = float(sys.argv[3]), float(sys.argv[4])
updates = rate * seconds
cpu = (u1 + s1) - (u0 + s0)
print(f"peer_updates_per_s={rate:.2f}")
print(f"peer_updates_per_cpu_s={updates / cpu:.2f}")
PY

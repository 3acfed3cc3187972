#!/usr/bin/env bash
# The arm in the loop end to end, real processes over loopback DDS: softarm-rig with its
# built-in model of the hidden arm (deploy/rig/hidden_arm.conf: geometry and actuation
# off the nominal arm, tracker noise) in lock-step (--rig.driver sim --rig.realtime
# false), and `softarm
# drive` (open and closed loop), `softarm calibrate --rig --dynamic` on a short plan, the
# operator's e-stop and release, SIGINT of a drive; then the same drive through an
# external driver (deploy/rig/sample_driver.py on the hidden arm) when the softarm Python
# package is built.
#
# usage: drive_rig_e2e.sh BIN_DIR SOURCE_DIR [PYTHONPATH [PYTHON]]
set -euo pipefail
bin=$1
src=$2
pythonpath=${3:-}
python=${4:-/usr/bin/python3}
[[ -x "$bin/softarm-rig" ]] || { echo "SKIP: $bin/softarm-rig is not built"; exit 77; }
work=$(mktemp -d /tmp/softarm_rig_e2e_XXXXXX)
run_id="rig_e2e_$$"
net=(--run.id "$run_id" --transport.loopback_only true)
cleanup() {
  [[ -n "${rig_pid:-}" ]] && kill "$rig_pid" 2>/dev/null || true
  [[ -n "${drive_pid:-}" ]] && kill "$drive_pid" 2>/dev/null || true
  wait 2>/dev/null || true
  [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  echo "--- rig log"; tail -30 "$work/rig.log" 2>/dev/null || true
  for f in "$work"/*.out "$work"/*.err; do [[ -f "$f" ]] && { echo "--- $f"; tail -20 "$f"; }; done
  exit 1
}
start_rig() {  # start_rig DRIVER [RIG FLAGS...]
  "$bin/softarm-rig" "${net[@]}" --rig.realtime false --rig.driver "$@" >"$work/rig.log" 2>&1 &
  rig_pid=$!
}
stop_rig() {
  kill "$rig_pid" 2>/dev/null || true
  wait "$rig_pid" 2>/dev/null || true
  rig_pid=""
}
rows() { grep -c '^[0-9]' "$1"; }
# drive NAME ARGS...: runs drive, its exit code in $code
drive() {
  local name=$1
  shift
  set +e
  "$bin/softarm" drive "${net[@]}" --policy "$work/policy.pb" --out "$work/$name.csv" "$@" \
    >"$work/$name.out" 2>"$work/$name.err"
  code=$?
  set -e
}

# A tiny policy (drive runs any valid policy file; its errors are not the point here).
"$bin/softarm" train-local --local.budget_env_steps 300 --local.eval_every_env_steps 300 \
  --evaluator.heldout_count 2 --evaluator.sequence_count 0 --evaluator.workspace_curves 0 \
  --out "$work/policy.pb" >"$work/train.out" 2>&1 || fail "train-local"

start_rig sim --config "$src/deploy/rig/hidden_arm.conf" --rig.sim.tip_noise_mm 0.1
drive open --target 162 72 307 --steps 100 --timeout 10
[[ $code == 0 ]] || fail "drive open loop exit $code"
grep -q '^result=ok' "$work/open.out" || fail "drive open loop: no result=ok"
[[ $(rows "$work/open.csv") == 100 ]] || fail "drive open loop: $(rows "$work/open.csv") rows"
drive closed --target 162 72 307 --steps 100 --closed-loop --timeout 10
[[ $code == 0 ]] || fail "drive closed loop exit $code"
grep -q 'closed loop' "$work/closed.out" || fail "drive closed loop: not closed loop"
drive track --trajectory paper_line_1 --timeout 10
[[ $code == 0 ]] || fail "drive trajectory exit $code"
grep -q 'mean_tracking_error_mm=' "$work/track.out" || fail "drive trajectory: no tracking error"

# Calibration through the rig: a two-minute dynamic plan finds the hidden arm (its
# connector is 19 mm, the nominal one 20; 19.14 +- 0.03 fitted from this plan).
set +e
"$bin/softarm" calibrate --rig "${net[@]}" --dynamic --plan 120 --timeout 10 \
  --out "$work/arm.conf" >"$work/calibrate.out" 2>"$work/calibrate.err"
code=$?
set -e
[[ $code == 0 ]] || fail "calibrate --rig --dynamic exit $code"
[[ $(rows "$work/arm.rig_dynamic.csv") == 12000 ]] || fail "dynamic log rows"
grep -q '^actuation\.dead_time_steps' "$work/arm.conf" || fail "arm.conf without actuation keys"
connector=$(sed -n 's/^arm\.connector_mm = //p' "$work/arm.conf")
awk "BEGIN{exit !($connector > 18.7 && $connector < 19.3)}" ||
  fail "fitted connector $connector mm, the hidden arm's is 19"

# The operator: e-stop refuses the next drive, release lets it run.
"$bin/softarm" rig estop "${net[@]}" --reason e2e >"$work/estop.out" 2>&1 || fail "rig estop"
grep -q '^status=ESTOPPED' "$work/estop.out" || fail "rig estop: not ESTOPPED"
drive refused --target 162 72 307 --steps 10 --timeout 2
[[ $code == 1 ]] || fail "drive while e-stopped: exit $code"
"$bin/softarm" rig release "${net[@]}" >"$work/release.out" 2>&1 || fail "rig release"
drive again --target 162 72 307 --steps 10 --timeout 10
[[ $code == 0 ]] || fail "drive after release: exit $code"

# SIGINT: drive sends its last command and exits 130 with result=stopped.
"$bin/softarm" drive "${net[@]}" --policy "$work/policy.pb" --target 162 72 307 \
  --steps 1000000 --out "$work/sigint.csv" >"$work/sigint.out" 2>"$work/sigint.err" &
drive_pid=$!
sleep 2
kill -INT "$drive_pid"
set +e
wait "$drive_pid"
code=$?
set -e
drive_pid=""
[[ $code == 130 ]] || fail "drive after SIGINT: exit $code"
grep -q '^result=stopped' "$work/sigint.out" || fail "drive after SIGINT: no result=stopped"
stop_rig

# An external driver that is not softarm's code path: the sample driver on the hidden arm.
if [[ -n "$pythonpath" ]] && PYTHONPATH="$pythonpath" "$python" -c "import softarm" 2>/dev/null; then
  export PYTHONPATH="$pythonpath"
  start_rig "$python $src/deploy/rig/sample_driver.py --arm $src/deploy/rig/hidden_arm.conf"
  drive external --target 162 72 307 --steps 100 --timeout 10
  [[ $code == 0 ]] || fail "drive through the sample driver: exit $code"
  [[ $(rows "$work/external.csv") == 100 ]] || fail "drive through the sample driver: rows"
  stop_rig
else
  echo "note: the softarm Python package is not importable; the sample driver part is skipped"
fi
echo "PASS: drive, calibrate --rig, estop/release, SIGINT through softarm-rig"

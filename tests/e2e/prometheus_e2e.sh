#!/usr/bin/env bash
# `softarm watch --prometheus` scraped with a real HTTP client (curl) during a real run:
# the names carry the softarm_ prefix and the run/role/process labels (and worker and
# reason labels, not names, for the per-worker and per-reason counters), the learner's and
# workers' counters grow between two scrapes, every metric the Grafana example dashboard
# (deploy/grafana) plots is served, and promtool accepts the format.
#
# usage: prometheus_e2e.sh BIN_DIR SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
work=$(mktemp -d /tmp/softarm_prom_XXXXXX)
run_id="prom_$$"
cleanup() {
  [[ -n "${watch_pid:-}" ]] && kill "$watch_pid" 2>/dev/null || true
  [[ -n "${train_pid:-}" ]] && kill "$train_pid" 2>/dev/null || true
  wait 2>/dev/null || true
  [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  echo "--- watch stderr"; cat "$work/watch.err" 2>/dev/null || true
  echo "--- train output"; tail -20 "$work/train.out" 2>/dev/null || true
  exit 1
}
command -v curl >/dev/null || { echo "SKIP: curl is not installed"; exit 77; }

"$bin/softarm" train --run.id "$run_id" --run.root "$work/runs" --train.workers 2 \
  --train.budget_seconds 60 --train.stop_at_paper_bars false --no-plots --quiet \
  >"$work/train.out" 2>&1 &
train_pid=$!
"$bin/softarm" watch --run.id "$run_id" --transport.loopback_only true \
  --prometheus 127.0.0.1:0 2>"$work/watch.err" &
watch_pid=$!
url=""
for _ in $(seq 100); do
  url=$(grep -o 'http://127.0.0.1:[0-9]*/metrics' "$work/watch.err" || true)
  [[ -n "$url" ]] && break
  sleep 0.1
done
[[ -n "$url" ]] || fail "watch never said where it serves"

# First scrape once the learner has updated and a worker has stepped.
scrape() { curl -sf --max-time 5 "$url"; }
value() {  # value METRIC LABEL_SUBSTRING FILE: the first matching sample's value
  { grep "^$1{" "$3" | grep -F -- "$2" | head -1 | awk '{print $NF}'; } || true
}
for _ in $(seq 60); do
  scrape >"$work/first.txt" || true
  u=$(value softarm_updates_total 'role="learner"' "$work/first.txt")
  e=$(value softarm_env_steps_total 'role="worker"' "$work/first.txt")
  [[ -n "$u" && -n "$e" ]] && awk "BEGIN{exit !($u > 0 && $e > 0)}" && break
  sleep 1
done
[[ -n "${u:-}" && -n "${e:-}" ]] || fail "no learner updates / worker env steps after 60 s: $(head -c 2000 "$work/first.txt")"
sleep 5
scrape >"$work/second.txt" || fail "second scrape failed"
u2=$(value softarm_updates_total 'role="learner"' "$work/second.txt")
e2=$(value softarm_env_steps_total 'role="worker"' "$work/second.txt")
awk "BEGIN{exit !($u2 > $u)}" || fail "learner updates did not grow: $u -> $u2"
awk "BEGIN{exit !($e2 > $e)}" || fail "worker env steps did not grow: $e -> $e2"

# Names and labels: every sample of ours is softarm_*, labelled with this run.
grep -v '^#' "$work/second.txt" | grep -v '^softarm_' | grep -v '^exposer_' | grep -q . &&
  fail "a sample without the softarm_ prefix: $(grep -v '^#' "$work/second.txt" | grep -v '^softarm_' | grep -v '^exposer_' | head -3)"
for role in learner worker evaluator; do
  grep -q "^softarm_up{process=\"[^\"]*\",role=\"$role\",run=\"$run_id\"} 1" "$work/second.txt" ||
    fail "no live $role in the scrape"
done
grep -q "^softarm_up{process=\"worker-1\"" "$work/second.txt" || fail "second worker missing"
# A worker or a reject reason is a label of one family, never part of a metric's name.
for w in worker-0 worker-1; do
  grep -q "^softarm_batches_taken_total{.*worker=\"$w\"}" "$work/second.txt" ||
    fail "no softarm_batches_taken_total{worker=\"$w\"}"
done
grep -q '^softarm_rejected_total{.*reason="oversized"' "$work/second.txt" ||
  fail 'no softarm_rejected_total{reason="oversized"}'
grep -Eq '^softarm_(batches_taken|rejected)_[a-z0-9_]*_total' "$work/second.txt" &&
  fail "a worker or reason in a metric name: $(grep -E '^softarm_(batches_taken|rejected)_[a-z0-9_]*_total' "$work/second.txt" | head -3)"
for family in softarm_batches_taken_total softarm_rejected_total; do
  [[ $(grep -c "^# TYPE $family counter" "$work/second.txt") == 1 ]] || fail "not one TYPE line for $family"
done
# The dashboard plots only what is served (evaluation gauges appear with the first report).
for _ in $(seq 30); do
  grep -q '^softarm_eval_score{' "$work/second.txt" && break
  sleep 1
  scrape >"$work/second.txt" || true
done
for name in $(grep -o 'softarm_[a-z_]*' "$src/deploy/grafana/softarm-dashboard.json" | sort -u); do
  grep -q "^$name{" "$work/second.txt" || fail "the dashboard plots $name, which is not served"
done
if command -v promtool >/dev/null; then
  promtool check metrics <"$work/second.txt" >"$work/promtool.out" 2>&1 ||
    fail "promtool rejects the format: $(cat "$work/promtool.out")"
  echo "promtool check metrics: ok ($(wc -l <"$work/promtool.out") lint remarks)"
else
  echo "note: promtool not installed, format not linted (the counters and labels were checked)"
fi
echo "ok: $(grep -vc '^#' "$work/second.txt") samples; updates $u -> $u2, env steps $e -> $e2"

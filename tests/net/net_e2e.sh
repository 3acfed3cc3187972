#!/usr/bin/env bash
# Several hosts for real: the services as built, each on its own host (a network
# namespace, tests/net/netns.sh), over UDP on a bridge, with the faults a network has.
#
# usage: net_e2e.sh BIN_DIR CASE [--key value ...]   (the flags go into the shared run.conf)
#
# CASE faults: multicast discovery. learner and evaluator on h1, a Cyclone DDS worker on
#   h2, a Fast DDS worker on h3, `watch` on an operator host. 20 % of the UDP of h2 and h3
#   dropped for NET_LOSS_S (15), then h3 cut off for NET_CUT_S (25: longer than both
#   vendors' leases, Cyclone 10 s and Fast DDS 20 s, so it is forgotten and must be
#   discovered again; the issue's 30 s would add 5 s to a label that must stay under 5
#   minutes and test nothing more), then healed: h3's worker must
#   act with the weights the learner had at the heal within 5 s (ctest runs it with a
#   60 s worker.credit_timeout_s, so that only the write-off of its credit window when
#   the learner's reader is matched again lets it act in time). Learning must reach the
#   e2e bar (>= 150 k env steps and a report with position success >= 0.5). Then the
#   workers are stopped and each one's batches_published must equal the learner's
#   batches_taken.<worker> with transitions_gaps and _missing 0 (nothing the learner
#   acked was lost, nothing taken twice). Then SIGKILL of h2's worker (restarted on h2,
#   acts with the current weights within 10 s) and of the learner (restarted on h1:
#   resumes from its checkpoint, losing at most one checkpoint period; both workers
#   follow it and act with its weights), and `pull` from the operator host.
# CASE unicast: multicast off (transport.multicast false, every host's multicast dropped
#   by nftables), unicast peers. learner on h1, Fast DDS worker on h2, Cyclone worker on
#   h3, the evaluator (Cyclone) on its own host h4, `watch` and `pull` from the operator
#   host: both workers act with learned weights and feed the learner with gaps 0, the
#   evaluator on h4 reports, pull gets the policy from h4 and names it.
# CASE bench (docs/benchmarks.md, not a ctest): learner and evaluator on h1, NET_WORKERS
#   worker hosts (vendors alternating), NET_LOSS_PCT % of the worker hosts' UDP dropped
#   throughout, until a report meets the precision goal or NET_BENCH_S; prints the time to
#   the goal, the learner's mean updates/s and inserts/s and each process's CPU seconds.
# CASE discovery_server: Fast DDS only, multicast dropped everywhere, no peers: every
#   process is a client of `fastdds discovery` on h1. Both workers act with learned
#   weights and feed the learner, watch sees everyone, pull works; a Cyclone process
#   given the server is refused (exit 2 naming transport.discovery_server), and so is a
#   mixed `softarm train` with one.
#
# Exit 0 passed, 1 failed (with the reason and the logs' tails), 77 skipped (not root, no
# namespaces or nftables: see netns.sh; the reason is printed).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=$1 case=$2
shift 2
# shellcheck source=tests/net/netns.sh
source "$here/netns.sh"
net_require

work=$(mktemp -d "/tmp/softarm_net_${case}_XXXXXX")
run_id="net_${case}_$$"
q() { python3 "$here/net_check.py" "$@"; }
cleanup() {
  net_down
  [[ "${KEEP:-0}" == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  local f
  for f in "$work"/*.log; do
    [[ -f $f ]] || continue
    echo "--- $f"
    grep -v '\] \[debug\] ' "$f" | tail -n 12
  done
  exit 1
}
wait_for() {  # wait_for SECONDS DESCRIPTION COMMAND...
  local limit=$1 what=$2
  shift 2
  local end=$((SECONDS + limit))
  until "$@"; do
    ((SECONDS < end)) || fail "timed out after ${limit}s waiting for: $what"
    sleep 0.5
  done
}
now() { date +%s.%N; }
at_least() { awk -v a="$1" -v b="$2" 'BEGIN{exit !(a >= b)}'; }

# The shared configuration: the same file on every host (docs/operations.md "Several
# hosts"); per host only its address, its vendor, its worker id and its runs folder.
conf="$work/run.conf"
domain=$(($$ % 200 + 20))
{
  echo "run.id = $run_id"
  echo "transport.domain_id = $domain"
  echo "transport.loopback_only = false"
  echo "learner.checkpoint_every_updates = 1000"
  echo "learner.checkpoint_every_s = 100000"
  # Datagrams within the bridge's MTU (1500): with the tuned 64 KB datagrams the 20 %
  # packet loss loses nearly every datagram (~45 IP fragments each) and stops the data
  # (docs/operations.md "Several hosts"); NET_MAX_MESSAGE_BYTES=0 shows that.
  echo "transport.max_message_bytes = ${NET_MAX_MESSAGE_BYTES:-1472}"
  while (($#)); do
    echo "${1#--} = $2"
    shift 2
  done
} >"$conf"
stream="$work/watch.jsonl"

# service HOST NAME VENDOR BINARY [flags...]: starts a service on HOST, log in NAME.log.
service() {
  local host=$1 name=$2 vendor=$3 binary=$4
  shift 4
  net_start "$host" "$work/$name.log" "$bin/$binary" --config "$conf" \
    --transport.interface "$(net_addr "$host")" --transport.dds "$vendor" "$@"
  eval "pid_${name//-/_}=$NET_LAST_PID"
}
log_level=debug  # the learner's and workers' logs time the weights (net_check.py acts)
learner() { service "$1" learner "$2" softarm-learner --run.root "$work/$1/runs" --log.level "$log_level"; }
evaluator() { service "$1" evaluator "$2" softarm-evaluator --run.root "$work/$1/runs"; }
worker() {  # worker HOST INDEX VENDOR
  service "$1" "worker-$2" "$3" softarm-worker --worker.id "worker-$2" --worker.index "$2" \
    --log.level "$log_level"
}
watcher() {  # the operator's live JSON stream
  net_start op "$stream" "$bin/softarm" watch --json --config "$conf" \
    --transport.interface "$(net_addr op)" --transport.dds "$1"
}
pull() {  # pull VENDOR: from the operator host
  net_exec op "$bin/softarm" pull --config "$conf" --transport.interface "$(net_addr op)" \
    --transport.dds "$1" --out "$work/best.pb" --timeout 20 >"$work/pull.out" 2>&1 ||
    fail "pull from the operator host: $(cat "$work/pull.out")"
  grep -q '^version=' "$work/pull.out" || fail "pull printed no version"
  echo "ok: pull from the operator host: $(grep -E '^(evaluator|version|position_success)=' \
    "$work/pull.out" | tr '\n' ' ')"
}
acting() {  # acting SOURCE MIN_VERSION: its latest policy_version gauge is >= MIN_VERSION
  local v
  v=$(q gauge "$stream" "$1" policy_version) && at_least "$v" "$2"
}
both_acting() { acting worker-0 2 && acting worker-1 2; }
counter_above() {  # counter_above SOURCE NAME VALUE
  local v
  v=$(q counter "$stream" "$1" "$2") && ((v > $3))
}
learned() {  # the e2e bar (tests/e2e/train_e2e.sh: 150 k env steps, position success 0.5)
  local steps best
  steps=$(q steps "$stream" || echo 0)
  best=$(q best-success "$stream" || echo 0)
  ((steps >= 150000)) && at_least "$best" 0.5
}
no_gaps() {
  local g m
  g=$(q counter "$stream" learner transitions_gaps) || fail "the learner reported no gap counter"
  m=$(q counter "$stream" learner transitions_missing) || fail "no missing counter"
  ((g == 0 && m == 0)) || fail "the learner saw transition gaps: gaps=$g missing=$m"
  echo "ok: learner transitions_gaps=0 transitions_missing=0"
}
saw_everyone() {
  local who seen
  seen=$(q sources "$stream" || true)  # not piped into grep -q: pipefail and SIGPIPE
  for who in "$@"; do
    grep -qx "$who" <<<"$seen" || fail "watch on the operator host never showed $who"
  done
  echo "ok: watch on the operator host showed $*"
}
report_learning() {
  echo "ok: learned: env_steps=$(q steps "$stream") best_position_success=$(q best-success "$stream")"
}
# sent_equals_taken WORKER...: stops the workers (SIGTERM: they flush and wait for acks),
# then each one's published batch count must equal what the learner took from it.
sent_equals_taken() {
  local w pid sent taken
  for w in "$@"; do
    pid=pid_${w//-/_}
    kill -TERM "${!pid}"
  done
  for w in "$@"; do
    pid=pid_${w//-/_}
    wait_for 20 "$w to stop" bash -c "! kill -0 ${!pid} 2>/dev/null"
  done
  for w in "$@"; do
    sent=$(q batches "$work/$w.log") || fail "$w did not log its batch count"
    # The learner takes what waits in its reader as its rate limiter allows: wait while
    # it makes progress (it reports once a second).
    local end=$((SECONDS + 20)) last=-1
    while :; do
      taken=$(q counter "$stream" learner "batches_taken.$w" || echo -1)
      [[ $taken == "$sent" ]] && break
      ((taken <= sent)) || fail "$w published $sent batches, the learner took $taken: more"
      ((taken == last)) || end=$((SECONDS + 20))
      last=$taken
      ((SECONDS < end)) || fail "$w published $sent batches, the learner took $taken (no progress for 20 s)"
      sleep 0.5
    done
    echo "ok: $w published $sent batches, the learner took $taken"
  done
}

case $case in
  faults)
    loss_s=${NET_LOSS_S:-15} cut_s=${NET_CUT_S:-25}
    net_up h1 h2 h3 op
    learner h1 cyclonedds
    evaluator h1 fastdds
    worker h2 0 cyclonedds
    worker h3 1 fastdds
    watcher cyclonedds
    wait_for 90 "both workers acting with learned weights" both_acting
    echo "ok: multicast discovery across 4 hosts, both workers acting with learned weights"
    # The ports each vendor listens on (docs/operations.md's firewall table).
    for h in h1 h2 h3; do
      echo "net: UDP sockets on $h: $(net_exec "$h" ss -ulnpH | awk '{split($NF, p, "\""); print p[2] "@" $4}' | sort | tr '\n' ' ')"
    done

    net_loss h2 20
    net_loss h3 20
    echo "net: 20 % of UDP dropped on h2 and h3 for ${loss_s}s"
    sleep "$loss_s"
    net_unloss h2
    net_unloss h3
    net_cut h3
    echo "net: h3 cut off for ${cut_s}s"
    sleep "$cut_s"
    net_heal h3
    t_heal=$(now)
    v_heal=$(q published "$work/learner.log" "$t_heal") || fail "no weights published before the heal"
    wait_for 30 "worker-1 acting with v$v_heal after the heal" q acts "$work/worker-1.log" "$t_heal" "$v_heal"
    caught=$(q acts "$work/worker-1.log" "$t_heal" "$v_heal")
    latency=${caught##*latency_s=}
    echo "net: healed; the learner had published v$v_heal; worker-1 then: $caught"
    at_least 5 "$latency" || fail "the cut-off worker took ${latency}s (> 5 s) to act with current weights"
    echo "ok: the cut-off worker acts with current weights ${latency}s after the heal"

    # A hang guard only: under foreign load this machine's learner ran at ~55 updates/s.
    wait_for 400 "learning to the e2e bar" learned
    report_learning
    sent_equals_taken worker-0 worker-1
    no_gaps

    # SIGKILL of a worker: restarted on its host, it acts with the current weights.
    # Their first lives' logs stay for a failure's tails (the heal above).
    mv "$work/worker-0.log" "$work/worker-0.first.log"
    mv "$work/worker-1.log" "$work/worker-1.first.log"
    worker h2 0 cyclonedds
    worker h3 1 fastdds
    wait_for 30 "the restarted workers acting" grep -q 'acting with' "$work/worker-0.log"
    wait_for 30 "the restarted workers acting" grep -q 'acting with' "$work/worker-1.log"
    kill -KILL "$pid_worker_0"
    wait "$pid_worker_0" 2>/dev/null || true
    t_restart=$(now)
    worker h2 0 cyclonedds
    v_now=$(q published "$work/learner.log" "$t_restart")
    wait_for 20 "the SIGKILLed worker, restarted, acting with v$v_now" \
      q acts "$work/worker-0.log" "$t_restart" "$v_now"
    echo "ok: worker-0 SIGKILLed and restarted on h2: $(q acts "$work/worker-0.log" "$t_restart" "$v_now")"

    # SIGKILL of the learner: restarted on h1, resumes from its checkpoint, workers follow.
    wait_for 60 "a learner checkpoint" grep -q 'checkpoint learner-' "$work/learner.log"
    before=$(q counter "$stream" learner updates)
    kill -KILL "$pid_learner"
    wait "$pid_learner" 2>/dev/null || true
    mv "$work/learner.log" "$work/learner-killed.log"
    t_restart=$(now)
    learner h1 cyclonedds
    wait_for 60 "the learner resuming" grep -q 'resumed from' "$work/learner.log"
    resumed=$(sed -n 's/.*resumed from .* (\([0-9]*\) updates.*/\1/p' "$work/learner.log")
    lost=$((before - resumed))
    echo "net: the learner had >= $before updates, resumed at $resumed"
    ((resumed > 0 && lost <= 1000 + 64)) || fail "resumed at $resumed after $before updates: lost more than a checkpoint period"
    for w in worker-0 worker-1; do
      wait_for 30 "$w following the restarted learner" \
        grep -q 'following the successor learner' "$work/$w.log"
      wait_for 30 "$w acting with the restarted learner's weights" \
        q acts "$work/$w.log" "$t_restart" $((resumed + 2))
      echo "ok: $w follows the restarted learner: $(q acts "$work/$w.log" "$t_restart" $((resumed + 2)))"
    done
    wait_for 30 "the restarted learner updating" counter_above learner updates "$resumed"
    no_gaps
    pull cyclonedds
    saw_everyone learner evaluator worker-0 worker-1
    ;;

  unicast)
    net_up h1 h2 h3 h4 op
    for h in h1 h2 h3 h4 op; do net_no_multicast "$h"; done
    peers="$(net_addr h1),$(net_addr h2),$(net_addr h3),$(net_addr h4),$(net_addr op)"
    printf 'transport.multicast = false\ntransport.peers = %s\n' "$peers" >>"$conf"
    learner h1 fastdds
    worker h2 0 fastdds
    worker h3 1 cyclonedds
    evaluator h4 cyclonedds
    watcher fastdds
    # Discovery and data flow (the learning bar is the faults case's: one learning run
    # keeps the label under 5 minutes).
    wait_for 90 "both workers acting with learned weights over unicast" both_acting
    for w in worker-0 worker-1; do
      wait_for 30 "the learner taking $w's batches" counter_above learner "batches_taken.$w" 2
    done
    wait_for 60 "an evaluation report from h4" q best-success "$stream"
    echo "ok: unicast discovery: workers acting, learner taking from both, evaluator on h4 reporting"
    no_gaps
    pull fastdds
    grep -q "^evaluator=.*pid $pid_evaluator " "$work/pull.out" ||
      fail "pull did not name the evaluator on h4 (pid $pid_evaluator): $(grep evaluator= "$work/pull.out")"
    saw_everyone learner evaluator worker-0 worker-1
    for h in h1 h2 h3 h4; do
      dropped=$(ip netns exec "$(net_ns "$h")" nft list table inet softarm_nomcast |
        sed -n 's/.*counter packets \([0-9]*\).*/\1/p')
      echo "net: multicast packets dropped on $h: ${dropped:-?}"
    done
    echo "ok: unicast peers with multicast off"
    ;;

  discovery_server)
    command -v fastdds >/dev/null || fail "no fastdds command (Debian package fastdds-tools, deploy/setup)"
    net_up h1 h2 h3 op
    for h in h1 h2 h3 op; do net_no_multicast "$h"; done
    server="$(net_addr h1):11811"
    echo "transport.discovery_server = $server" >>"$conf"
    net_start h1 "$work/discovery.log" fastdds discovery -i 0 -l "$(net_addr h1)" -p 11811
    learner h1 fastdds
    evaluator h1 fastdds
    worker h2 0 fastdds
    worker h3 1 fastdds
    watcher fastdds
    wait_for 90 "both workers acting with learned weights through the discovery server" both_acting
    for w in worker-0 worker-1; do
      wait_for 30 "the learner taking $w's batches" counter_above learner "batches_taken.$w" 0
    done
    echo "ok: discovery through the server: both workers acting, the learner takes from both"
    pull fastdds
    saw_everyone learner evaluator worker-0 worker-1
    no_gaps

    # Cyclone does not speak the protocol: a configuration error (exit 2, the key named)
    # before anything joins DDS.
    set +e
    net_exec h2 "$bin/softarm-worker" --config "$conf" --transport.dds cyclonedds \
      --worker.id worker-9 >"$work/cyclone_client.out" 2>&1
    rc=$?
    "$bin/softarm" train --run.id "${run_id}_mixed" --run.root "$work/mixed" \
      --transport.dds fastdds --train.worker_dds cyclonedds \
      --transport.discovery_server "$server" >"$work/mixed_train.out" 2>&1
    rc_train=$?
    set -e
    ((rc == 2)) || fail "a Cyclone worker with a discovery server exited $rc, not 2"
    grep -q 'transport.discovery_server' "$work/cyclone_client.out" ||
      fail "the Cyclone worker's error does not name the key: $(cat "$work/cyclone_client.out")"
    ((rc_train == 2)) || fail "a mixed softarm train with a discovery server exited $rc_train, not 2"
    grep -q 'transport.discovery_server' "$work/mixed_train.out" ||
      fail "the mixed train's error does not name the key: $(cat "$work/mixed_train.out")"
    [[ ! -e "$work/mixed" ]] || fail "the refused mixed train wrote $work/mixed"
    echo "ok: Cyclone with a discovery server refused: $(head -n 1 "$work/cyclone_client.out")"
    ;;

  bench)
    n=${NET_WORKERS:-2} loss=${NET_LOSS_PCT:-0} cap=${NET_BENCH_S:-300}
    log_level=info
    hosts=()
    for i in $(seq "$n"); do hosts+=("w$i"); done
    net_up h1 "${hosts[@]}" op
    for i in $(seq "$n"); do ((loss == 0)) || net_loss "w$i" "$loss"; done
    t0=$(now)
    learner h1 cyclonedds
    evaluator h1 cyclonedds
    for i in $(seq "$n"); do
      if ((i % 2)); then worker "w$i" $((i - 1)) cyclonedds; else worker "w$i" $((i - 1)) fastdds; fi
    done
    watcher cyclonedds
    end=$((SECONDS + cap))
    until goal=$(q goal "$stream" "$t0"); do
      ((SECONDS < end)) || break
      sleep 2
    done
    t1=$(now)
    tick=$(getconf CLK_TCK)
    cpu() { awk -v t="$tick" '{printf "%.1f", ($14 + $15) / t}' "/proc/$1/stat"; }
    figures="cpu_s learner=$(cpu "$pid_learner") evaluator=$(cpu "$pid_evaluator")"
    for i in $(seq 0 $((n - 1))); do
      p=pid_worker_$i
      figures+=" worker-$i=$(cpu "${!p}")"
    done
    echo "bench: workers=$n loss_pct=$loss ${goal:-goal=not_reached_in_${cap}s}" \
      "success_0.5_after_s=$(q reached "$stream" "$t0" 0.5 || echo never)"
    echo "bench: elapsed_s=$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.1f", b - a}')" \
      "env_steps=$(q steps "$stream") updates=$(q counter "$stream" learner updates)" \
      "inserted=$(q counter "$stream" learner inserted)"
    echo "bench: learner updates_per_s=$(q mean "$stream" learner updates_per_s "$t0" "$t1")" \
      "inserts_per_s=$(q mean "$stream" learner inserts_per_s "$t0" "$t1")" \
      "gaps=$(q counter "$stream" learner transitions_gaps)"
    echo "bench: $figures"
    [[ -n ${goal:-} ]] || exit 1
    ;;

  *)
    echo "unknown case '$case'" >&2
    exit 2
    ;;
esac
echo "PASS: net $case"

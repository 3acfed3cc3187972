#!/usr/bin/env bash
# Hosts for tests/net: network namespaces on one bridge, sourced by the test scripts.
#
# Every host is a namespace ${NET_PREFIX}_<name> with eth0 = 10.77.0.<index>/24 (and lo),
# cabled by a veth pair to the bridge br0 in namespace ${NET_PREFIX}_br; nothing is
# created in the caller's own namespace, so deleting the namespaces removes everything.
# NET_PREFIX is "sanet<pid of the test>"; net_up first removes the namespaces of earlier
# runs whose test process is gone (a crashed or killed run), and net_down (installed as
# an EXIT trap by the caller) kills what runs in this run's namespaces and deletes them.
#
# Faults are nftables rules, one table per fault and host, so each can be removed alone:
# - net_loss HOST PCT: PCT % of the host's UDP dropped, in (input hook in the host) and
#   out (ingress hook of its bridge port: the sender sees no error, as on a real wire);
# - net_cut HOST: everything on its wire dropped both ways (a partition); net_heal HOST;
# - net_no_multicast HOST: multicast (224.0.0.0/4) dropped both ways.
#
# net_require exits 77 (ctest SKIP_RETURN_CODE) with the reason when this machine cannot
# make such hosts (not root, no ip/nft, no namespaces): skipped, never passed.
NET_PREFIX="sanet$$"
NET_SUBNET=10.77.0
declare -A NET_INDEX=()
NET_PIDS=()

net_require() {
  local why=""
  if [[ $(id -u) -ne 0 ]]; then
    why="needs root (ip netns, veth, nftables)"
  elif ! command -v ip >/dev/null; then
    why="no ip command (iproute2)"
  elif ! command -v nft >/dev/null; then
    why="no nft command (nftables)"
  else
    local probe="sanetprobe$$"
    if ! ip netns add "$probe" 2>/dev/null; then
      why="cannot create network namespaces (ip netns add failed)"
    elif ! ip netns exec "$probe" nft add table inet softarm_probe 2>/dev/null; then
      why="nftables does not work in a network namespace"
    elif ! ip link add sanetprobe0 netns "$probe" type veth peer name sanetprobe1 netns "$probe" \
      2>/dev/null; then
      why="cannot create veth pairs"
    fi
    ip netns del "$probe" 2>/dev/null || true
  fi
  if [[ -n $why ]]; then
    echo "SKIP: tests/net $why"
    exit 77
  fi
}

# Kills what runs in namespace $1 (processes this suite started there) and deletes it.
net_delete_ns() {
  local ns=$1 p
  for p in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$p" 2>/dev/null || true; done
  ip netns del "$ns" 2>/dev/null || true
}

# Namespaces of earlier runs whose test process is gone.
net_clean_stale() {
  local ns pid
  for ns in $(ip netns list 2>/dev/null | awk '{print $1}' | grep -E '^sanet[0-9]+_' || true); do
    pid=${ns#sanet}
    pid=${pid%%_*}
    if [[ $pid != "$$" ]] && ! kill -0 "$pid" 2>/dev/null; then
      echo "net: removing $ns, left by an earlier run (pid $pid is gone)"
      net_delete_ns "$ns"
    fi
  done
}

# net_up NAME... : the bridge and one host per name, indices 1, 2, ... in order.
net_up() {
  net_clean_stale
  local br="${NET_PREFIX}_br" i=0 name ns
  ip netns add "$br"
  ip -n "$br" link set lo up
  ip -n "$br" link add br0 type bridge
  # No IGMP snooping: without a querier the bridge would stop forwarding multicast.
  ip -n "$br" link set br0 type bridge mcast_snooping 0
  ip -n "$br" link set br0 up
  for name in "$@"; do
    i=$((i + 1))
    ns="${NET_PREFIX}_$name"
    NET_INDEX[$name]=$i
    ip netns add "$ns"
    ip link add eth0 netns "$ns" type veth peer name "p$i" netns "$br"
    ip -n "$ns" link set lo up
    ip -n "$ns" addr add "$NET_SUBNET.$i/24" dev eth0
    ip -n "$ns" link set eth0 up
    # Multicast discovery needs a route for the groups.
    ip -n "$ns" route add 224.0.0.0/4 dev eth0
    ip -n "$br" link set "p$i" master br0
    ip -n "$br" link set "p$i" up
  done
}

net_down() {
  local p ns
  for p in "${NET_PIDS[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for _ in $(seq 50); do
    local alive=0
    for p in "${NET_PIDS[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    ((alive)) || break
    sleep 0.1
  done
  for ns in $(ip netns list 2>/dev/null | awk '{print $1}' | grep -E "^${NET_PREFIX}_" || true); do
    net_delete_ns "$ns"
  done
}

net_addr() { echo "$NET_SUBNET.${NET_INDEX[$1]}"; }
net_ns() { echo "${NET_PREFIX}_$1"; }

# net_exec HOST CMD... : runs CMD on HOST in the foreground.
net_exec() {
  local host=$1
  shift
  ip netns exec "$(net_ns "$host")" "$@"
}

# net_start HOST LOG CMD... : starts CMD on HOST in the background (stdout and stderr to
# LOG); its pid is in NET_LAST_PID (ip netns exec execs the command: the pid is CMD's).
net_start() {
  local host=$1 log=$2
  shift 2
  ip netns exec "$(net_ns "$host")" "$@" >"$log" 2>&1 &
  NET_LAST_PID=$!
  NET_PIDS+=("$NET_LAST_PID")
}

net_nft() {  # net_nft NAMESPACE: nft script on stdin
  ip netns exec "$1" nft -f -
}

net_loss() {  # net_loss HOST PERCENT
  local host=$1 pct=$2 i=${NET_INDEX[$1]}
  net_nft "$(net_ns "$host")" <<NFT
table inet softarm_loss {
  chain in {
    type filter hook input priority 0; policy accept;
    iifname "eth0" meta l4proto udp numgen random mod 100 < $pct drop
  }
}
NFT
  net_nft "${NET_PREFIX}_br" <<NFT
table netdev softarm_loss_$i {
  chain out {
    type filter hook ingress device "p$i" priority 0; policy accept;
    meta protocol ip ip protocol udp numgen random mod 100 < $pct drop
  }
}
NFT
}

net_unloss() {  # net_unloss HOST
  local i=${NET_INDEX[$1]}
  ip netns exec "$(net_ns "$1")" nft delete table inet softarm_loss
  ip netns exec "${NET_PREFIX}_br" nft delete table netdev "softarm_loss_$i"
}

net_cut() {  # net_cut HOST: a partition of HOST from every other host
  local host=$1 i=${NET_INDEX[$1]}
  net_nft "$(net_ns "$host")" <<NFT
table inet softarm_cut {
  chain in {
    type filter hook input priority -10; policy accept;
    iifname "eth0" drop
  }
}
NFT
  net_nft "${NET_PREFIX}_br" <<NFT
table netdev softarm_cut_$i {
  chain out {
    type filter hook ingress device "p$i" priority -10; policy accept;
    drop
  }
}
NFT
}

net_heal() {  # net_heal HOST
  local i=${NET_INDEX[$1]}
  ip netns exec "$(net_ns "$1")" nft delete table inet softarm_cut
  ip netns exec "${NET_PREFIX}_br" nft delete table netdev "softarm_cut_$i"
}

net_no_multicast() {  # net_no_multicast HOST: no multicast in or out of HOST
  local host=$1 i=${NET_INDEX[$1]}
  net_nft "$(net_ns "$host")" <<NFT
table inet softarm_nomcast {
  chain in {
    type filter hook input priority -20; policy accept;
    ip daddr 224.0.0.0/4 counter drop
  }
}
NFT
  net_nft "${NET_PREFIX}_br" <<NFT
table netdev softarm_nomcast_$i {
  chain out {
    type filter hook ingress device "p$i" priority -20; policy accept;
    meta protocol ip ip daddr 224.0.0.0/4 counter drop
  }
}
NFT
}

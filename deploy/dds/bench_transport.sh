#!/usr/bin/env bash
# Transport benchmark with the Cyclone ddsperf reference, in one session, all on
# 127.0.0.1 (docs/benchmarks.md reports its output).
#   deploy/dds/bench_transport.sh [BUILD_DIR] [SECONDS]
# Uses `softarm bench transport` when the CLI has it, else tests/transport/transport_peer.
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
seconds=${2:-5}
# One 1000-transition TransitionBatch (obs 9, action 6) serializes to 116930 bytes.
batch_bytes=116930

lo=$(mktemp)
trap 'rm -f "$lo"' EXIT
cat >"$lo" <<'XML'
<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>
XML
# ddsperf with the same tuning file the library embeds, confined to loopback.
export CYCLONEDDS_URI="file://$PWD/deploy/dds/cyclonedds.xml,file://$lo"
echo "== ddsperf throughput, size $batch_bytes, ${seconds}s"
ddsperf -i 96 -D "$((seconds + 2))" sub > /tmp/ddsperf_sub.$$ 2>&1 &
sub=$!
sleep 0.5
ddsperf -i 96 -D "$((seconds + 1))" pub size "$batch_bytes" > /dev/null 2>&1
wait "$sub" || true
# Mean of the per-second receive rates after the first second (kS/s).
grep "size $batch_bytes" /tmp/ddsperf_sub.$$ | awk '{for(i=1;i<=NF;i++) if($i=="rate") r[n++]=$(i+1)}
  END {s=0; c=0; for(i=1;i<n;i++){s+=r[i]; c++} if(c) printf "ddsperf_samples_per_s=%.0f\n", s/c*1000}'
rm -f /tmp/ddsperf_sub.$$
echo "== ddsperf 2 MiB ping-pong (round trip)"
ddsperf -i 95 -D "$((seconds + 2))" pong > /dev/null 2>&1 &
pong=$!
sleep 0.5
ddsperf -i 95 -D "$((seconds + 1))" ping size 2MiB 2>&1 | grep "size 2097152" | tail -1
wait "$pong" || true
unset CYCLONEDDS_URI

for dds in cyclonedds fastdds; do
  echo "== softarm transport benchmark, $dds"
  if "$build/bin/softarm" bench transport --help > /dev/null 2>&1; then
    "$build/bin/softarm" bench transport --dds "$dds" --seconds "$seconds"
  else
    "$build/tests/transport/transport_peer" --dds "$dds" --role bench --domain 97 \
      --seconds "$seconds" --samples 200
  fi
done

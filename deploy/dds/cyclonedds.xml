<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS tuning for softarm (Cyclone DDS 0.10). libs/transport embeds this file at
  build time and appends a generated fragment for the run's interface, multicast and
  peer settings (see libs/transport/cyclonedds/cyclone_participant.cc); it also works
  on its own:  CYCLONEDDS_URI=file://$PWD/deploy/dds/cyclonedds.xml
  Why each setting (docs/transport.md has the measurements):
  - MaxMessageSize / FragmentSize: defaults (14720 B / 1344 B) cut a 2 MB weight sample
    into ~1600 fragments; 64 KB datagrams with ~62 KB fragments cut it into 34. ddsperf
    at 2 MiB over loopback: ~25/s -> ~1.7k/s on a quiet machine, ~130/s -> ~500/s on
    the loaded 2-core dev VM.
  - Socket buffers: a 2 MB sample arrives as one burst of datagrams; a small receive
    buffer drops fragments and costs retransmit round trips.
  - SharedMemory off: iceoryx transport does not interoperate with Fast DDS; all
    traffic is standard RTPS over UDPv4.
  - WhcHigh: lets a writer keep several MB unacknowledged before throttling, so bursts
    of transition batches stream instead of stop-and-wait. WhcHighInit: from its first
    sample, not after the adaptive watermark has grown on acks (a new writer matched
    with a dead reader would otherwise block at once).
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>62000B</FragmentSize>
    </General>
    <SharedMemory>
      <Enable>false</Enable>
    </SharedMemory>
    <Internal>
      <SocketReceiveBufferSize min="default" max="8MB"/>
      <SocketSendBufferSize min="default" max="8MB"/>
      <Watermarks>
        <WhcHigh>8MB</WhcHigh>
        <!-- Not Cyclone's adaptive 30 kB start: a new writer (a worker following a
             successor learner renews its transitions writer) could then send one batch
             and blocked until the dead learner's reader, which never acks, was dropped
             at its lease end (~10 s, tests/net). -->
        <WhcHighInit>8MB</WhcHighInit>
      </Watermarks>
    </Internal>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- Unicast discovery probes the ports of indices 0..N on every peer; several
           services and test processes share one host. -->
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
    </Discovery>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>

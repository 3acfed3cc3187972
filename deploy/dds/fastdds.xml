<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS 2.9 tuning for softarm. libs/transport embeds this file at build time, loads
  it with load_XML_profiles_string and takes the participant QoS of profile
  "softarm_participant" from it; the run's interface, multicast and peer settings are
  applied on top in code (libs/transport/fastdds/fastdds_participant.cc). Topic QoS is
  not here: it comes from libs/transport/qos.h, the single table both backends use.
  It also works on its own: FASTRTPS_DEFAULT_PROFILES_FILE=deploy/dds/fastdds.xml
  Why each setting (docs/transport.md has the measurements):
  - Only a UDPv4 transport (useBuiltinTransports false): the default shared-memory
    transport does not interoperate with Cyclone DDS; all traffic is standard RTPS.
  - maxMessageSize 65500: 64 KB datagrams, so a 2 MB weight sample is 33 fragments.
  - send/receive buffers 8 MB: a 2 MB sample arrives as one burst of datagrams (the
    kernel caps the request at net.core.[rw]mem_max).
  - intraprocess_delivery OFF: see the comment at library_settings.
  - maxInitialPeersRange 60: unicast discovery probes participant ids 0..59 on each
    peer; several services and test processes share one host.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <library_settings>
    <!-- Process-wide. Intra-process delivery bypasses the RTPS protocol between a
         writer and a reader of the same process; with a full keep-all reader it never
         re-sends what the reader refused, so the writer blocks forever (seen with Fast
         DDS 2.9.1). Off, in-process peers use loopback UDP like everyone else. -->
    <intraprocess_delivery>OFF</intraprocess_delivery>
  </library_settings>
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>softarm_udpv4</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>8388608</sendBufferSize>
        <receiveBufferSize>8388608</receiveBufferSize>
        <maxMessageSize>65500</maxMessageSize>
        <maxInitialPeersRange>60</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="softarm_participant">
      <rtps>
        <name>softarm</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>softarm_udpv4</transport_id>
        </userTransports>
        <sendSocketBufferSize>8388608</sendSocketBufferSize>
        <listenSocketBufferSize>8388608</listenSocketBufferSize>
      </rtps>
    </participant>
  </profiles>
</dds>

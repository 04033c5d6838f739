<?xml version="1.0" encoding="UTF-8" ?>
<!--
  gaitid: an annotated Cyclone DDS (0.10) configuration for a gait lab
  network. NOT used by the tests, the demo or the benchmarks (they use
  loopback.xml). Install as /etc/gaitid/cyclonedds.xml; gaitd.service points
  CYCLONEDDS_URI at it. Capture PCs (Vicon/Qualisys/Kinect bridges) and
  clients use the same file with their own interface name.

  Assumptions of this example (adapt them):
  - a dedicated capture VLAN 10.20.0.0/24 on interface "enp3s0" of each host;
  - multicast is not reliable on the lab switches (IGMP snooping without a
    querier is common), so discovery is unicast to a list of known peers;
  - capture streams are ~100-250 Hz x 16 joints (~500 B per frame): well
    under 1 MB/s per stream, no need for jumbo frames.
-->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/master/etc/cyclonedds.xsd">
  <!-- Domain Id="any": the domain id comes from the application (gaitd's
       domain_id option, the clients' domain option). Use a lab-specific id
       (e.g. 17) so that other DDS systems on the network (ROS 2 uses 0 by
       default) never see gaitid's topics. -->
  <Domain Id="any">
    <General>
      <Interfaces>
        <!-- Only the capture network: never the campus/Internet uplink.
             A name ("enp3s0") or an address ("10.20.0.5") works. -->
        <NetworkInterface name="enp3s0" />
      </Interfaces>
      <!-- "false" with unicast discovery below; "spdp" would multicast only
           discovery if the switches handle it; "true" multicasts data too. -->
      <AllowMulticast>false</AllowMulticast>
      <!-- Below the path MTU minus IP/UDP headers: avoids IP fragmentation
           of large samples (replies, IdentifyResult with candidates);
           Cyclone fragments at the DDSI level instead. -->
      <MaxMessageSize>1400B</MaxMessageSize>
      <!-- IPv4 only on this VLAN. -->
      <Transport>udp</Transport>
    </General>
    <Discovery>
      <!-- Unicast discovery needs participant indices: each process takes
           the lowest free one; peers are probed on the ports of indices
           0..MaxAutoParticipantIndex (size it to the processes per host). -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers>
        <!-- gaitd host, capture PCs, review stations. -->
        <Peer address="10.20.0.5" />   <!-- gaitd -->
        <Peer address="10.20.0.11" />  <!-- Vicon bridge -->
        <Peer address="10.20.0.12" />  <!-- Kinect bridge -->
        <Peer address="10.20.0.30" />  <!-- clinician workstation -->
      </Peers>
      <!-- How long a silent participant stays known (its writers' data,
           e.g. StreamInfo, remains until then). -->
      <LeaseDuration>10s</LeaseDuration>
    </Discovery>
    <Internal>
      <Watermarks>
        <!-- Writer history cache high watermark: with RELIABLE Frames a
             capture writer blocks (max 100 ms) when gaitd falls this far
             behind; raise it for many streams per writer. -->
        <WhcHigh>1MB</WhcHigh>
      </Watermarks>
      <!-- Socket receive buffer: bursts of frames from several capture
           systems arrive together; a larger buffer avoids drops. The
           kernel's net.core.rmem_max must allow it. -->
      <SocketReceiveBufferSize min="1MB" />
      <!-- Samples gaitd keeps per capture writer that arrived after a lost
           datagram, while it is retransmitted (default 128): a writer of
           many streams sends far more than 128 in the time a repair takes,
           and what does not fit is retransmitted too (see loopback.xml:
           a few dropped datagrams then cost 100 MB of retransmissions and
           frames lost for good). 65536 holds 0.65 s of 1000 streams. -->
      <PrimaryReorderMaxSamples>65536</PrimaryReorderMaxSamples>
    </Internal>
    <!-- Security: when the capture network is shared with other
         equipment, run every participant under DDS Security
         (authentication, access control, encryption). Do not configure
         it here: deploy/security/gait-security-kit makes one identity per
         participant, with a <Security> fragment to append to this file in
         CYCLONEDDS_URI (deploy/security/README.md). Biometric templates
         never cross the wire, but frames are biometric data and results
         name people. -->
    <Tracing>
      <!-- warnings and errors of Cyclone itself go to gaitd's stderr
           (the journal under systemd) -->
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>

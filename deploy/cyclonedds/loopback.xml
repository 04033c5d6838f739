<?xml version="1.0" encoding="UTF-8" ?>
<!--
  gaitid: Cyclone DDS configuration for tests, the demo and benchmarks.

  Loopback only: the interface is `lo`, multicast is off and discovery is
  unicast to 127.0.0.1, so nothing leaves the machine. Every process that
  gaitid's tests, demo or benchmarks start uses this file through
  CYCLONEDDS_URI=file://.../loopback.xml and a domain id of its own
  (ROS_DOMAIN_ID-like isolation: each test picks a distinct id).

  Cyclone's built-in default multicasts SPDP on the first external
  interface; never run gaitid's processes without a configuration.
-->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/master/etc/cyclonedds.xsd">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" />
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <!-- Unicast discovery needs a participant index per process: each
           process takes the lowest free one, and peers are probed on the
           ports of indices 0..MaxAutoParticipantIndex. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1" />
      </Peers>
    </Discovery>
    <Internal>
      <!-- Hundreds of 100 Hz streams into one reader overrun the kernel's
           default UDP receive buffer in bursts; ask for 4 MiB (capped by
           net.core.rmem_max; Cyclone warns and goes on when it gets less). -->
      <SocketReceiveBufferSize min="default" max="4MiB" />
      <!-- A writer blocks (up to the reliability's max blocking time) when
           this much of what it sent is not acknowledged yet. 500 kB is 16 ms
           of frames from 512 streams at 100 Hz, and a few hundred
           IdentifyResults: a reader whose acknowledgements are a little late
           (its receive thread waiting for a CPU) stalled the publisher and
           gaitd's workers. 8 MB: about a quarter of a second at 1000
           streams. -->
      <Watermarks>
        <WhcHigh>8MB</WhcHigh>
      </Watermarks>
      <!-- Samples a reader keeps that arrived after a gap, per writer,
           while the gap is retransmitted (default 128). One writer of
           1000 streams at 100 Hz sends 100 samples a millisecond: a
           datagram dropped by a full socket buffer was repaired only after
           the next ~1 ms of samples had been thrown away too, and their
           retransmission overflowed the buffer again. Measured (4 s steps
           at 1000 streams): 7 to 91 dropped datagrams cost 64 to 127 MB
           of retransmissions and 34k to 118k frames lost for good; with
           65536 (0.65 s, memory only while a gap is open) 7 and 62
           dropped datagrams cost 0.5 and 3.6 MB and no frame. -->
      <PrimaryReorderMaxSamples>65536</PrimaryReorderMaxSamples>
    </Internal>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>

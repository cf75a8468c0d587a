<?xml version="1.0" encoding="UTF-8"?>
<!-- dexphase's default Cyclone DDS configuration for local sessions, tests and benchmarks:
     discovery and data stay on the loopback interface (no multicast, unicast discovery of
     127.0.0.1 only). A hand on a real network needs its own configuration
     (CYCLONEDDS_URI or `--dds-config FILE`, docs/hil.md). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>

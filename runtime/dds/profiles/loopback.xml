<?xml version="1.0" encoding="UTF-8"?>
<!-- pointact loopback profile (dds.md §4): everything on 127.0.0.1, unicast discovery, no multicast.
     Used by the tests, the rig and the demo; also right for a single-computer robot setup.
     Large samples (VL features, up to 1 MiB, and VLM images) need WhcHigh above one sample and large
     fragments: on loopback the MTU is 64 KiB, so 64 KB fragments avoid IP fragmentation losses. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>65000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>50</MaxAutoParticipantIndex>
      <Peers><Peer Address="127.0.0.1"/></Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="default" max="8MiB"/>
      <Watermarks><WhcHigh>4MiB</WhcHigh></Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>

<?xml version="1.0" encoding="UTF-8"?>
<!-- pointact secure profile: the robot profile's network settings (default interface, multicast
     discovery, the large-sample settings of dds.md §3), for use with DDS Security. pointact adds the
     Security element from the config's dds.security (dir, role: the files of pointact-security), and
     refuses this profile without it. The governance then requires every participant to authenticate,
     encrypts discovery and the command topics, and signs every RTPS message. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Internal>
      <SocketReceiveBufferSize min="default" max="8MiB"/>
      <Watermarks><WhcHigh>4MiB</WhcHigh></Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>

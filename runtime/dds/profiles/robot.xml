<?xml version="1.0" encoding="UTF-8"?>
<!-- pointact profile for a robot network: the default interface selection and multicast discovery,
     with the large-sample settings of dds.md §3 (VL features ~1 MiB at 10 Hz). Raise the kernel's
     limit on the robot computer: sysctl -w net.core.rmem_max=8388608. FragmentSize stays below the MTU
     of a real NIC. -->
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

// Keeps the loopback profile on the loopback interface. Cyclone DDS 0.10 binds its receive sockets to
// 0.0.0.0 whatever the configuration (ddsi_udp.c: bind_to_any is fixed for DDSI_TRAN_QOS_RECV_*; it
// becomes configurable only after 0.10), so `Interfaces/NetworkInterface name="lo"` alone still accepts
// datagrams from the network. These functions bind those sockets to the `lo` device (SO_BINDTODEVICE).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pointact/core/status.h"

namespace pointact::dds {

/// One of this process's IPv4 UDP sockets, as the kernel reports it.
struct UdpSocket {
  int fd = -1;
  std::uint32_t addr = 0;  ///< bound address, host byte order (0 = INADDR_ANY)
  std::uint16_t port = 0;
  std::string device;         ///< SO_BINDTODEVICE, "" when not bound to a device
  bool device_known = false;  ///< false when the kernel (or an emulator: qemu-user) cannot report it
};

/// Every IPv4 UDP socket this process holds (from /proc/self/fd).
std::vector<UdpSocket> list_udp_sockets();

/// The UDP ports Cyclone uses for `domain_id` with its default port mapping (DDSI 9.6.1.1: PB 7400,
/// DG 250): [first, last].
struct DomainPorts {
  std::uint16_t first = 0;
  std::uint16_t last = 0;
};
DomainPorts domain_ports(int domain_id);

/// Binds each socket of the domain's port range that is bound to INADDR_ANY to the `lo` device, so it
/// receives only what arrived on loopback. `*confined` counts them. An error if one cannot be bound
/// (kernels before 5.7 require CAP_NET_RAW), naming the firewall rule that closes the ports instead.
Status confine_domain_sockets_to_loopback(int domain_id, int* confined);

}  // namespace pointact::dds

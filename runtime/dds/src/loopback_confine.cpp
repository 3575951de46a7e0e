#include "pointact/dds/loopback_confine.h"

#include <arpa/inet.h>
#include <dirent.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace pointact::dds {
namespace {

constexpr int kPortBase = 7400;           // DDSI default PB
constexpr int kDomainGain = 250;          // DDSI default DG
constexpr int kParticipantGain = 2;       // PG
constexpr int kMaxParticipantIndex = 50;  // the loopback profile's MaxAutoParticipantIndex

// A port Cyclone itself binds for the domain: multicast discovery and data (d0 = 0, d2 = 1) and each
// participant index's unicast discovery and data (d1 = 10, d3 = 11). Nothing else in the domain's
// range (which can overlap the ephemeral ports for high domain ids) is touched.
bool cyclone_port(int domain_id, int port) {
  const int off = port - (kPortBase + kDomainGain * domain_id);
  if (off == 0 || off == 1) return true;
  return off >= 10 && off < 10 + kParticipantGain * (kMaxParticipantIndex + 1) + 2;
}

// fd's IPv4 UDP socket, if that is what it is.
bool udp_socket_of(int fd, UdpSocket* out) {
  int type = 0;
  socklen_t len = sizeof type;
  if (getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &len) != 0 || type != SOCK_DGRAM) return false;
  sockaddr_in addr{};
  len = sizeof addr;
  if (getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0 || addr.sin_family != AF_INET) return false;
  out->fd = fd;
  out->addr = ntohl(addr.sin_addr.s_addr);
  out->port = ntohs(addr.sin_port);
  char device[IFNAMSIZ + 1] = {};
  len = IFNAMSIZ;
  if (getsockopt(fd, SOL_SOCKET, SO_BINDTODEVICE, device, &len) == 0) {
    out->device.assign(device, strnlen(device, len));
    out->device_known = true;
  }
  return true;
}

}  // namespace

std::vector<UdpSocket> list_udp_sockets() {
  std::vector<UdpSocket> sockets;
  DIR* dir = opendir("/proc/self/fd");
  if (dir == nullptr) return sockets;
  const int own = dirfd(dir);
  while (const dirent* e = readdir(dir)) {
    char* end = nullptr;
    const long fd = std::strtol(e->d_name, &end, 10);
    if (end == e->d_name || *end != '\0' || fd == own) continue;
    UdpSocket s;
    if (udp_socket_of(static_cast<int>(fd), &s)) sockets.push_back(s);
  }
  closedir(dir);
  return sockets;
}

DomainPorts domain_ports(int domain_id) {
  const int first = kPortBase + kDomainGain * domain_id;
  DomainPorts p;
  p.first = static_cast<std::uint16_t>(first);
  p.last = static_cast<std::uint16_t>(first + kDomainGain - 1 > 65535 ? 65535 : first + kDomainGain - 1);
  return p;
}

Status confine_domain_sockets_to_loopback(int domain_id, int* confined) {
  *confined = 0;
  const DomainPorts ports = domain_ports(domain_id);
  for (const UdpSocket& s : list_udp_sockets()) {
    if (s.addr != INADDR_ANY || s.port < ports.first || s.port > ports.last || !cyclone_port(domain_id, s.port) ||
        s.device == "lo") {
      continue;
    }
    if (!s.device.empty()) {
      return Status::error(StatusCode::kUnavailable,
                           "dds.profile loopback: the socket on UDP port %u is bound to device '%s', not lo",
                           static_cast<unsigned>(s.port), s.device.c_str());
    }
    static constexpr char kLo[] = "lo";
    if (setsockopt(s.fd, SOL_SOCKET, SO_BINDTODEVICE, kLo, sizeof kLo) != 0) {
      const int err = errno;
      return Status::error(StatusCode::kUnavailable,
                           "dds.profile loopback: cannot bind the receive socket on UDP port %u to lo (%s; kernels "
                           "before 5.7 need CAP_NET_RAW): it would accept datagrams from the network. Grant "
                           "CAP_NET_RAW, or close the ports with: nft add rule inet filter input iifname != \"lo\" "
                           "udp dport %u-%u drop",
                           static_cast<unsigned>(s.port), std::strerror(err), static_cast<unsigned>(ports.first),
                           static_cast<unsigned>(ports.last));
    }
    ++*confined;
  }
  return Status::ok();
}

}  // namespace pointact::dds

// The process's one DDS participant (dds.md §7.5: create/delete are slow and tear down the domain's
// threads). The domain is created from an XML profile first, because a bad profile otherwise makes
// Cyclone silently fall back to its defaults (dds.md §4).
#pragma once

#include <dds/dds.h>

#include <string>

#include "pointact/core/status.h"

namespace pointact::dds {

/// DDS Security (OMG DDS Security 1.1, Cyclone's builtin plugins): the files pointact-security writes
/// for one participant role, all in `dir`: identity_ca.pem, permissions_ca.pem, governance.p7s,
/// ROLE.pem, ROLE.key, ROLE.permissions.p7s. Empty `dir`: no security.
struct DdsSecurity {
  std::string dir;
  std::string role;
  bool enabled() const { return !dir.empty(); }
  /// The path of one of the files above ("identity_ca.pem", "ROLE.pem", …).
  std::string file(const std::string& name) const;
};

/// Where the participant's Cyclone configuration comes from: "loopback", "robot" and "secure" are the
/// shipped profiles (runtime/dds/profiles; secure is robot's network settings and requires
/// `security`), "default" is Cyclone's own (CYCLONEDDS_URI if set), anything else is the path of an
/// XML file. `security`, when enabled, is added to any of them.
struct DdsSettings {
  int domain_id = 0;
  std::string profile = "loopback";
  DdsSecurity security;
};

/// `xml` (a CycloneDDS configuration with one Domain element) with the Security element for `security`.
Status add_security_to_profile(const std::string& xml, const DdsSecurity& security, std::string* out);

/// A config's dds.profile value: a shipped profile's name as is, a relative XML path against the config
/// file's folder `base_dir` ("" = as is).
std::string resolve_profile(const std::string& profile, const std::string& base_dir);

/// The XML of a shipped profile (compiled in, so the binary needs no data files), or "" if unknown.
const char* builtin_profile_xml(const std::string& name);

class Participant {
 public:
  Participant() = default;
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// Creates the domain and participant; an error names the profile or the Cyclone error (for security,
  /// the plugin's own words: "certificate has expired", "Subject name is invalid", …). On the loopback
  /// profile, the receive sockets are then bound to the lo device (loopback_confine.h).
  Status create(const DdsSettings& settings);
  void destroy();
  dds_entity_t handle() const { return participant_; }
  bool valid() const { return participant_ > 0; }
  /// How many receive sockets the loopback profile bound to lo (0 on other profiles).
  int loopback_sockets() const { return loopback_sockets_; }

 private:
  dds_entity_t domain_ = 0;
  dds_entity_t participant_ = 0;
  int loopback_sockets_ = 0;
};

}  // namespace pointact::dds

// Proves at start-up that Cyclone DDS loads and can create a participant on the given config,
// without publishing anything.
#pragma once

#include <string>

namespace pointact::firmware {

/// Creates and deletes a participant on `domain_id` with Cyclone XML `config_xml`; empty on success,
/// else Cyclone's error text.
std::string probe_dds(int domain_id, const std::string& config_xml);

/// Loopback-only config (shared/docs/dds.md §4) for self-tests on a machine with no network.
const char* loopback_dds_config();

/// Loads Cyclone's three DDS Security plugins the way libddsc does (by "libNAME.so", from the install
/// tree's lib/ or the system's), and checks their entry points; empty on success, else what is missing.
std::string probe_security_plugins();

}  // namespace pointact::firmware

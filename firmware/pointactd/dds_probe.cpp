#include "dds_probe.h"

#include <dds/dds.h>
#include <dlfcn.h>

namespace pointact::firmware {

const char* loopback_dds_config() {
  return "<CycloneDDS><Domain Id=\"any\"><General>"
         "<Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
         "<AllowMulticast>false</AllowMulticast></General>"
         "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
         "<Peers><Peer Address=\"127.0.0.1\"/></Peers></Discovery>"
         "</Domain></CycloneDDS>";
}

std::string probe_dds(int domain_id, const std::string& config_xml) {
  const dds_entity_t domain = dds_create_domain(static_cast<dds_domainid_t>(domain_id), config_xml.c_str());
  if (domain < 0) return std::string("dds_create_domain: ") + dds_strretcode(domain);
  const dds_entity_t participant = dds_create_participant(static_cast<dds_domainid_t>(domain_id), nullptr, nullptr);
  if (participant < 0) {
    dds_delete(domain);
    return std::string("dds_create_participant: ") + dds_strretcode(participant);
  }
  dds_delete(participant);
  dds_delete(domain);
  return "";
}

std::string probe_security_plugins() {
  // libddsc looks for "libNAME.so" along its RUNPATH (the install tree's lib/), then, in Debian's
  // build, in <libdir>/libddsc0debian/; the same two places here.
  static const char* const kPlugins[][2] = {{"dds_security_auth", "init_authentication"},
                                            {"dds_security_ac", "init_access_control"},
                                            {"dds_security_crypto", "init_crypto"}};
  std::string missing;
  for (const auto& p : kPlugins) {
    const std::string name = std::string("lib") + p[0] + ".so";
    void* h = dlopen(name.c_str(), RTLD_NOW | RTLD_LOCAL);
#ifdef POINTACT_MULTIARCH_DIR
    if (h == nullptr) h = dlopen((std::string(POINTACT_MULTIARCH_DIR "/libddsc0debian/") + name).c_str(), RTLD_NOW);
#endif
    if (h == nullptr) {
      missing += (missing.empty() ? "" : "; ") + name + ": " + dlerror();
      continue;
    }
    if (dlsym(h, p[1]) == nullptr) missing += (missing.empty() ? "" : "; ") + name + " lacks " + p[1];
    dlclose(h);
  }
  return missing;
}

}  // namespace pointact::firmware

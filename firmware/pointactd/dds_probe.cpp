#include "dds_probe.h"

#include <dds/dds.h>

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

}  // namespace pointact::firmware

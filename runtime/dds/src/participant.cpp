#include "pointact/dds/participant.h"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace pointact::dds {

const char* builtin_profile_xml_impl(const char* name);

const char* builtin_profile_xml(const std::string& name) {
  const char* xml = builtin_profile_xml_impl(name.c_str());
  return xml != nullptr ? xml : "";
}

Participant::~Participant() { destroy(); }

void Participant::destroy() {
  if (participant_ > 0) dds_delete(participant_);
  if (domain_ > 0) dds_delete(domain_);
  participant_ = domain_ = 0;
}

bool Participant::create(const DdsSettings& settings, std::string* error) {
  destroy();
  if (settings.domain_id < 0 || settings.domain_id > 232) {
    *error = "dds.domain: expected 0..232, found " + std::to_string(settings.domain_id);
    return false;
  }
  const auto domain_id = static_cast<dds_domainid_t>(settings.domain_id);
  std::string xml;
  if (settings.profile != "default") {
    xml = builtin_profile_xml(settings.profile);
    if (xml.empty()) {
      std::ifstream in(settings.profile);
      if (!in) {
        *error = "dds.profile: '" + settings.profile +
                 "' is neither a shipped profile (loopback, robot, default) nor a readable XML file";
        return false;
      }
      std::ostringstream ss;
      ss << in.rdbuf();
      xml = ss.str();
    }
    domain_ = dds_create_domain(domain_id, xml.c_str());
    if (domain_ < 0) {
      // Without this check Cyclone would create the participant with its defaults (dds.md §4).
      *error = "dds.profile '" + settings.profile + "': Cyclone refused the configuration (" +
               dds_strretcode(domain_) + "); an unknown element or an unattainable socket buffer minimum?";
      domain_ = 0;
      return false;
    }
  }
  participant_ = dds_create_participant(domain_id, nullptr, nullptr);
  if (participant_ < 0) {
    *error = std::string("dds_create_participant(domain ") + std::to_string(settings.domain_id) +
             "): " + dds_strretcode(participant_);
    participant_ = 0;
    destroy();
    return false;
  }
  return true;
}

}  // namespace pointact::dds

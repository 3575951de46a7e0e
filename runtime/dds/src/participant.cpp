#include "pointact/dds/participant.h"

#include <cstdio>

#include "pointact/core/file_io.h"
#include "pointact/dds/loopback_confine.h"

namespace pointact::dds {

const char* builtin_profile_xml_impl(const char* name);

std::string resolve_profile(const std::string& profile, const std::string& base_dir) {
  const bool shipped = profile == "loopback" || profile == "robot" || profile == "default";
  if (shipped || profile.empty() || profile[0] == '/' || base_dir.empty()) return profile;
  return base_dir + "/" + profile;
}

const char* builtin_profile_xml(const std::string& name) {
  const char* xml = builtin_profile_xml_impl(name.c_str());
  return xml != nullptr ? xml : "";
}

Participant::~Participant() { destroy(); }

void Participant::destroy() {
  if (participant_ > 0) dds_delete(participant_);
  if (domain_ > 0) dds_delete(domain_);
  participant_ = domain_ = 0;
  loopback_sockets_ = 0;
}

Status Participant::create(const DdsSettings& settings) {
  destroy();
  if (settings.domain_id < 0 || settings.domain_id > 232) {
    return Status::error(StatusCode::kInvalidArgument, "dds.domain: expected 0..232, found %d", settings.domain_id);
  }
  const auto domain_id = static_cast<dds_domainid_t>(settings.domain_id);
  std::string xml;
  if (settings.profile != "default") {
    xml = builtin_profile_xml(settings.profile);
    if (xml.empty()) {
      if (!core::read_file(settings.profile, &xml).is_ok()) {
        return Status::error(StatusCode::kNotFound,
                             "dds.profile: '%s' is neither a shipped profile (loopback, robot, default) nor a "
                             "readable XML file",
                             settings.profile.c_str());
      }
    }
    domain_ = dds_create_domain(domain_id, xml.c_str());
    if (domain_ < 0) {
      // Without this check Cyclone would create the participant with its defaults (dds.md §4).
      const dds_return_t rc = domain_;
      domain_ = 0;
      return Status::error(StatusCode::kInvalidArgument,
                           "dds.profile '%s': Cyclone refused the configuration (%s); an unknown element or an "
                           "unattainable socket buffer minimum?",
                           settings.profile.c_str(), dds_strretcode(rc));
    }
  }
  participant_ = dds_create_participant(domain_id, nullptr, nullptr);
  if (participant_ < 0) {
    const dds_return_t rc = participant_;
    participant_ = 0;
    destroy();
    return Status::error(StatusCode::kUnavailable, "dds_create_participant(domain %d): %s", settings.domain_id,
                         dds_strretcode(rc));
  }
  if (settings.profile == "loopback") {
    // Cyclone has now created every socket of the domain (one per purpose: ManySocketsMode single).
    const Status st = confine_domain_sockets_to_loopback(settings.domain_id, &loopback_sockets_);
    if (!st.is_ok()) {
      destroy();
      return st;
    }
  }
  return Status::ok();
}

}  // namespace pointact::dds

#include "pointact/dds/participant.h"

#include <unistd.h>

#include <cstdio>
#include <mutex>

#include "pointact/core/file_io.h"
#include "pointact/dds/loopback_confine.h"

namespace pointact::dds {

const char* builtin_profile_xml_impl(const char* name);

namespace {

// Cyclone reports why a secure participant was refused only in its log; this keeps the errors and
// warnings logged while one participant is created (the sink is process-wide: one at a time).
struct LogCapture {
  std::mutex mu;
  std::string text;
  static void sink(void* self, const dds_log_data_t* d) {
    auto* c = static_cast<LogCapture*>(self);
    if ((d->priority & (DDS_LC_ERROR | DDS_LC_WARNING | DDS_LC_FATAL)) == 0) return;
    std::lock_guard<std::mutex> lock(c->mu);
    std::string line(d->message, d->size);
    while (!line.empty() && (line.back() == '\n' || line.back() == ' ')) line.pop_back();
    if (!line.empty()) c->text += (c->text.empty() ? "" : "; ") + line;
  }
};

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace

std::string DdsSecurity::file(const std::string& name) const { return dir + "/" + name; }

Status add_security_to_profile(const std::string& xml, const DdsSecurity& sec, std::string* out) {
  if (sec.role.empty()) return Status::error(StatusCode::kInvalidArgument, "dds.security: role is missing");
  const char* names[][2] = {
      {"identity CA", "identity_ca.pem"}, {"permissions CA", "permissions_ca.pem"}, {"governance", "governance.p7s"}};
  for (const auto& n : names) {
    if (access(sec.file(n[1]).c_str(), R_OK) != 0) {
      return Status::error(StatusCode::kNotFound,
                           "dds.security: the %s %s is missing or unreadable (pointact-security init)", n[0],
                           sec.file(n[1]).c_str());
    }
  }
  const std::string role_files[] = {sec.role + ".pem", sec.role + ".key", sec.role + ".permissions.p7s"};
  for (const std::string& f : role_files) {
    if (access(sec.file(f).c_str(), R_OK) != 0) {
      return Status::error(StatusCode::kNotFound,
                           "dds.security: %s of role '%s' is missing or unreadable (pointact-security issue %s)",
                           sec.file(f).c_str(), sec.role.c_str(), sec.role.c_str());
    }
  }
  if (xml.find("<Security") != std::string::npos || xml.find("<DDSSecurity") != std::string::npos) {
    return Status::error(StatusCode::kInvalidArgument,
                         "dds.security is set and the DDS profile has its own Security element: use one of them");
  }
  // With several Domain elements the Security element could land in one that does not apply to this
  // domain id, and the participant would start without security: refuse rather than guess.
  std::size_t domains = 0;
  for (std::size_t p = xml.find("<Domain"); p != std::string::npos; p = xml.find("<Domain", p + 1)) ++domains;
  const std::size_t at = xml.rfind("</Domain>");
  if (domains != 1 || at == std::string::npos) {
    return Status::error(StatusCode::kInvalidArgument,
                         "dds.security needs a DDS profile with exactly one Domain element (Id=\"any\"); this one "
                         "has %zu",
                         domains);
  }
  if (xml.find("Id=\"any\"") == std::string::npos && xml.find("Id='any'") == std::string::npos) {
    return Status::error(StatusCode::kInvalidArgument,
                         "dds.security needs the DDS profile's Domain element to be Id=\"any\"");
  }
  auto uri = [&](const std::string& f) { return "file:" + xml_escape(sec.file(f)); };
  const std::string element =
      "<Security><Authentication><IdentityCA>" + uri("identity_ca.pem") + "</IdentityCA><IdentityCertificate>" +
      uri(sec.role + ".pem") + "</IdentityCertificate><PrivateKey>" + uri(sec.role + ".key") +
      "</PrivateKey></Authentication><AccessControl><PermissionsCA>" + uri("permissions_ca.pem") +
      "</PermissionsCA><Governance>" + uri("governance.p7s") + "</Governance><Permissions>" +
      uri(sec.role + ".permissions.p7s") + "</Permissions></AccessControl><Cryptographic/></Security>";
  *out = xml.substr(0, at) + element + xml.substr(at);
  return Status::ok();
}

std::string resolve_profile(const std::string& profile, const std::string& base_dir) {
  const bool shipped = profile == "loopback" || profile == "robot" || profile == "secure" || profile == "default";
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
  if (settings.profile == "secure" && !settings.security.enabled()) {
    return Status::error(StatusCode::kInvalidArgument,
                         "dds.profile secure needs dds.security (dir and role: the files of pointact-security)");
  }
  if (settings.profile == "default" && settings.security.enabled()) {
    return Status::error(StatusCode::kInvalidArgument,
                         "dds.security needs a pointact profile (secure, loopback, robot or an XML file), not default");
  }
  std::string xml;
  if (settings.profile != "default") {
    xml = builtin_profile_xml(settings.profile);
    if (xml.empty()) {
      if (!core::read_file(settings.profile, &xml).is_ok()) {
        return Status::error(StatusCode::kNotFound,
                             "dds.profile: '%s' is neither a shipped profile (loopback, robot, secure, default) nor a "
                             "readable XML file",
                             settings.profile.c_str());
      }
    }
  }
  if (settings.security.enabled()) {
    std::string secured;
    POINTACT_RETURN_IF_ERROR(add_security_to_profile(xml, settings.security, &secured));
    xml = std::move(secured);
  }
  if (!xml.empty()) {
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
  LogCapture log;
  if (settings.security.enabled()) dds_set_log_sink(&LogCapture::sink, &log);
  participant_ = dds_create_participant(domain_id, nullptr, nullptr);
  if (settings.security.enabled()) {
    dds_set_log_sink(nullptr, nullptr);
    // Cyclone's warnings went to the capture instead of stderr: pass them on.
    if (participant_ > 0 && !log.text.empty()) std::fprintf(stderr, "dds: %s\n", log.text.c_str());
  }
  if (participant_ < 0) {
    const dds_return_t rc = participant_;
    participant_ = 0;
    destroy();
    if (settings.security.enabled()) {
      return Status::error(StatusCode::kUnavailable, "dds.security (role %s, %s): participant refused: %s",
                           settings.security.role.c_str(), settings.security.dir.c_str(),
                           log.text.empty() ? dds_strretcode(rc) : log.text.c_str());
    }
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

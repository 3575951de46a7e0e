#include "pointact/dds/dds_config.h"

namespace pointact::dds {

void read_dds_section(config::MapReader& m, const std::string& base_dir, DdsSettings* out) {
  if (m.has("domain")) out->domain_id = m.integer("domain", 0, 232);
  if (m.has("profile")) out->profile = resolve_profile(m.string("profile"), base_dir);
  if (m.has("security")) {
    config::MapReader s = m.map("security");
    const std::string dir = s.string("dir");
    out->security.dir = dir.empty() || dir[0] == '/' || base_dir.empty() ? dir : base_dir + "/" + dir;
    out->security.role = s.string("role");
    // The role names files in dir: a plain name, never a path.
    for (const char c : out->security.role) {
      if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_')) {
        s.fail("role", "expected a role name of a-z, 0-9, - and _ (pointact-security roles), found '" +
                           out->security.role + "'");
      }
    }
    if (out->security.role.empty() || out->security.dir.empty()) s.fail("role", "dir and role must not be empty");
    s.finish();
  }
  if (out->security.enabled() && out->domain_id > 230) {
    m.fail("domain",
           "DDS Security (governance and permissions) covers domains 0-230, found " + std::to_string(out->domain_id));
  }
  if (out->profile == "secure" && !out->security.enabled()) {
    m.fail("profile", "secure needs dds.security: {dir: <the files of pointact-security>, role: <this participant>}");
  }
}

}  // namespace pointact::dds

#include "pointact/dds/endpoint.h"

#include <cstdio>

namespace pointact::dds::detail {

Endpoint::~Endpoint() {
  if (entity_ > 0) dds_delete(entity_);
}

Status Endpoint::create(dds_entity_t pp, const dds_topic_descriptor_t* desc, const char* topic, TopicKind kind,
                        bool writer, const LivenessQos& liveness, int history_depth) {
  const char* what = writer ? "writer" : "reader";
  if (topic == nullptr) {
    return Status::error(StatusCode::kInvalidArgument, "dds: a %s %s needs a topic name", desc->m_typename, what);
  }
  std::snprintf(topic_name_, sizeof topic_name_, "%s", topic);
  // DDS Security refuses locally what this participant's permissions do not grant: say so plainly.
  static constexpr const char* kDenied =
      ": DDS Security: this participant's permissions (dds.security.role) do not allow it";
  topic_ = dds_create_topic(pp, desc, topic, nullptr, nullptr);
  if (topic_ < 0) {
    return Status::error(StatusCode::kUnavailable, "dds_create_topic '%s': %s%s", topic, dds_strretcode(topic_),
                         topic_ == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY ? kDenied : "");
  }
  dds_qos_t* q = make_qos(kind, liveness, history_depth);
  entity_ = writer ? dds_create_writer(pp, topic_, q, nullptr) : dds_create_reader(pp, topic_, q, nullptr);
  dds_delete_qos(q);
  if (entity_ < 0) {
    return Status::error(StatusCode::kUnavailable, "dds_create_%s '%s': %s%s", what, topic, dds_strretcode(entity_),
                         entity_ == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY ? kDenied : "");
  }
  return Status::ok();
}

bool Endpoint::take(void* sample, std::int64_t* source_stamp_ns) {
  void* buf[1] = {sample};
  dds_sample_info_t info;
  // KEEP_LAST 1 (a monitor: up to its depth, oldest first): a take returns 0 when nothing new arrived. Only samples
  // with valid data are taken: an "instance has no writers" notification (a peer left) would
  // otherwise overwrite the caller's last good sample with an empty one.
  const dds_return_t n = dds_take_mask(entity_, buf, &info, 1, 1, kTakeMask);
  if (n <= 0 || !info.valid_data) return false;
  if (source_stamp_ns != nullptr) *source_stamp_ns = info.source_timestamp;
  return true;
}

Status Endpoint::write(const void* sample) {
  const dds_return_t rc = dds_write(entity_, sample);
  if (rc != DDS_RETCODE_OK)
    return Status::error(StatusCode::kUnavailable, "dds_write '%s': %s", topic_name_, dds_strretcode(rc));
  return Status::ok();
}

int Endpoint::matched_writers() const {
  dds_subscription_matched_status_t st;
  if (dds_get_subscription_matched_status(entity_, &st) != DDS_RETCODE_OK) return 0;
  return static_cast<int>(st.current_count);
}

int Endpoint::matched_readers() const {
  dds_publication_matched_status_t st;
  if (dds_get_publication_matched_status(entity_, &st) != DDS_RETCODE_OK) return 0;
  return static_cast<int>(st.current_count);
}

}  // namespace pointact::dds::detail

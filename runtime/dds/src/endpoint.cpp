#include "pointact/dds/endpoint.h"

namespace pointact::dds {

namespace {
dds_entity_t make_topic(dds_entity_t pp, const dds_topic_descriptor_t* desc, const char* name, std::string* error) {
  const dds_entity_t t = dds_create_topic(pp, desc, name, nullptr, nullptr);
  if (t < 0) *error = std::string("dds_create_topic '") + name + "': " + dds_strretcode(t);
  return t;
}
}  // namespace

Reader::~Reader() {
  if (reader_ > 0) dds_delete(reader_);
}

bool Reader::create(dds_entity_t pp, const dds_topic_descriptor_t* desc, const char* topic, TopicKind kind,
                    std::string* error) {
  topic_ = make_topic(pp, desc, topic, error);
  if (topic_ < 0) return false;
  dds_qos_t* q = make_qos(kind);
  reader_ = dds_create_reader(pp, topic_, q, nullptr);
  dds_delete_qos(q);
  if (reader_ < 0) {
    *error = std::string("dds_create_reader '") + topic + "': " + dds_strretcode(reader_);
    return false;
  }
  return true;
}

bool Reader::take(void* sample, std::int64_t* source_stamp_ns) {
  void* buf[1] = {sample};
  dds_sample_info_t info;
  // KEEP_LAST 1: at most one sample waits; a take returns 0 when nothing new arrived. Only samples
  // with valid data are taken: an "instance has no writers" notification (a peer left) would
  // otherwise overwrite the caller's last good sample with an empty one.
  const dds_return_t n = dds_take_mask(reader_, buf, &info, 1, 1, kTakeMask);
  if (n <= 0 || !info.valid_data) return false;
  if (source_stamp_ns != nullptr) *source_stamp_ns = info.source_timestamp;
  return true;
}

int Reader::matched_writers() const {
  dds_subscription_matched_status_t st;
  if (dds_get_subscription_matched_status(reader_, &st) != DDS_RETCODE_OK) return 0;
  return static_cast<int>(st.current_count);
}

Writer::~Writer() {
  if (writer_ > 0) dds_delete(writer_);
}

bool Writer::create(dds_entity_t pp, const dds_topic_descriptor_t* desc, const char* topic, TopicKind kind,
                    std::string* error) {
  topic_ = make_topic(pp, desc, topic, error);
  if (topic_ < 0) return false;
  dds_qos_t* q = make_qos(kind);
  writer_ = dds_create_writer(pp, topic_, q, nullptr);
  dds_delete_qos(q);
  if (writer_ < 0) {
    *error = std::string("dds_create_writer '") + topic + "': " + dds_strretcode(writer_);
    return false;
  }
  return true;
}

dds_return_t Writer::write(const void* sample) { return dds_write(writer_, sample); }

int Writer::matched_readers() const {
  dds_publication_matched_status_t st;
  if (dds_get_publication_matched_status(writer_, &st) != DDS_RETCODE_OK) return 0;
  return static_cast<int>(st.current_count);
}

}  // namespace pointact::dds

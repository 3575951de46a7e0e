// Typed topic + reader/writer pairs over the participant. Readers take into the caller's preallocated
// sample (never a loan: loans re-allocate on every take without shared memory, dds.md §2), so a take of a
// fixed-size pointact type allocates nothing.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <string>

#include "pointact/dds/qos.h"

namespace pointact::dds {

/// What Reader::take takes: unread samples of live instances. Waitset read conditions use the same
/// mask, or a "writer left" notification (never taken) would keep them triggered.
inline constexpr std::uint32_t kTakeMask = DDS_NOT_READ_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ALIVE_INSTANCE_STATE;

class Reader {
 public:
  Reader() = default;
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  bool create(dds_entity_t participant, const dds_topic_descriptor_t* desc, const char* topic, TopicKind kind,
              std::string* error);
  /// Takes the newest unread sample into *sample (preallocated); true if there was one. *source_stamp_ns
  /// (optional) receives the writer's source timestamp.
  bool take(void* sample, std::int64_t* source_stamp_ns = nullptr);
  /// Number of writers currently matched (liveliness): lets a test or log see a peer come and go.
  int matched_writers() const;
  dds_entity_t handle() const { return reader_; }

 private:
  dds_entity_t topic_ = 0, reader_ = 0;
};

class Writer {
 public:
  Writer() = default;
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  bool create(dds_entity_t participant, const dds_topic_descriptor_t* desc, const char* topic, TopicKind kind,
              std::string* error);
  /// dds_write; returns the Cyclone return code (0 = ok).
  dds_return_t write(const void* sample);
  int matched_readers() const;
  dds_entity_t handle() const { return writer_; }

 private:
  dds_entity_t topic_ = 0, writer_ = 0;
};

}  // namespace pointact::dds

// Typed readers and writers over the participant: each message type's descriptor, topic name and QoS
// kind come from its TopicTraits (topics.h), so a topic cannot be opened with the wrong type or QoS.
// Readers take into the caller's preallocated sample (never a loan: loans re-allocate on every take
// without shared memory, dds.md §2), so a take of a fixed-size pointact type allocates nothing.
#pragma once

#include <dds/dds.h>

#include <cstdint>

#include "pointact/core/status.h"
#include "pointact/dds/qos.h"
#include "pointact/dds/topics.h"

namespace pointact::dds {

/// What Reader::take takes: unread samples of live instances. Waitset read conditions use the same
/// mask, or a "writer left" notification (never taken) would keep them triggered.
inline constexpr std::uint32_t kTakeMask = DDS_NOT_READ_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ALIVE_INSTANCE_STATE;

namespace detail {

/// The untyped entity pair behind Reader<T> / Writer<T>.
class Endpoint {
 public:
  Endpoint() = default;
  ~Endpoint();
  Endpoint(const Endpoint&) = delete;
  Endpoint& operator=(const Endpoint&) = delete;

  Status create(dds_entity_t participant, const dds_topic_descriptor_t* desc, const char* topic, TopicKind kind,
                bool writer, const LivenessQos& liveness = {}, int history_depth = 1);
  bool take(void* sample, std::int64_t* source_stamp_ns);
  Status write(const void* sample);
  int matched_writers() const;
  int matched_readers() const;
  dds_entity_t handle() const { return entity_; }

 private:
  dds_entity_t topic_ = 0, entity_ = 0;
  char topic_name_[128] = {};  ///< a copy: the caller's string may not outlive the endpoint
};

}  // namespace detail

template <class T>
class Reader {
 public:
  /// On the type's topic, or on `topic` (camera topics are configurable).
  Status create(dds_entity_t participant, const char* topic = TopicTraits<T>::kName) {
    return ep_.create(participant, TopicTraits<T>::descriptor(), topic, TopicTraits<T>::kKind, false);
  }
  /// Requesting a deadline and liveliness lease (see LivenessQos).
  Status create(dds_entity_t participant, const LivenessQos& liveness) {
    return ep_.create(participant, TopicTraits<T>::descriptor(), TopicTraits<T>::kName, TopicTraits<T>::kKind, false,
                      liveness);
  }
  /// A monitor's reader: it keeps the `history_depth` newest samples, so that one that runs late (a
  /// soak's observer on a loaded machine) still takes every sample; take() then returns them oldest first.
  Status create_monitor(dds_entity_t participant, int history_depth) {
    return ep_.create(participant, TopicTraits<T>::descriptor(), TopicTraits<T>::kName, TopicTraits<T>::kKind, false,
                      {}, history_depth);
  }
  /// Takes an unread sample into *sample (preallocated): the newest, with KEEP_LAST 1; a monitor's oldest
  /// first. True if there was one. *source_stamp_ns
  /// (optional) receives the writer's source timestamp.
  bool take(T* sample, std::int64_t* source_stamp_ns = nullptr) { return ep_.take(sample, source_stamp_ns); }
  /// Number of writers currently matched (liveliness): lets a test or log see a peer come and go.
  int matched_writers() const { return ep_.matched_writers(); }
  dds_entity_t handle() const { return ep_.handle(); }

 private:
  detail::Endpoint ep_;
};

template <class T>
class Writer {
 public:
  Status create(dds_entity_t participant, const char* topic = TopicTraits<T>::kName) {
    return ep_.create(participant, TopicTraits<T>::descriptor(), topic, TopicTraits<T>::kKind, true);
  }
  /// Offering a deadline and liveliness lease (see LivenessQos).
  Status create(dds_entity_t participant, const LivenessQos& liveness) {
    return ep_.create(participant, TopicTraits<T>::descriptor(), TopicTraits<T>::kName, TopicTraits<T>::kKind, true,
                      liveness);
  }
  Status write(const T& sample) { return ep_.write(&sample); }
  int matched_readers() const { return ep_.matched_readers(); }
  dds_entity_t handle() const { return ep_.handle(); }

 private:
  detail::Endpoint ep_;
};

}  // namespace pointact::dds

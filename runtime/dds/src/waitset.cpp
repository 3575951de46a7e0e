#include "pointact/dds/waitset.h"

namespace pointact::dds {

WaitSet::~WaitSet() { destroy(); }

void WaitSet::destroy() {
  for (int i = 0; i < num_conditions_; ++i) dds_delete(conditions_[i]);
  if (guard_ > 0) dds_delete(guard_);
  if (waitset_ > 0) dds_delete(waitset_);
  num_conditions_ = 0;
  guard_ = waitset_ = 0;
}

Status WaitSet::create(dds_entity_t participant) {
  destroy();  // a source started again gets a fresh wait-set, not a second set of conditions
  waitset_ = dds_create_waitset(participant);
  if (waitset_ < 0) return Status::error(StatusCode::kUnavailable, "dds_create_waitset: %s", dds_strretcode(waitset_));
  guard_ = dds_create_guardcondition(participant);
  if (guard_ < 0) {
    return Status::error(StatusCode::kUnavailable, "dds_create_guardcondition: %s", dds_strretcode(guard_));
  }
  const dds_return_t rc = dds_waitset_attach(waitset_, guard_, 0);
  if (rc != DDS_RETCODE_OK)
    return Status::error(StatusCode::kUnavailable, "dds_waitset_attach: %s", dds_strretcode(rc));
  return Status::ok();
}

Status WaitSet::attach_reader(dds_entity_t reader) {
  if (num_conditions_ == kMaxConditions)
    return Status::error(StatusCode::kInvalidArgument, "waitset: too many readers");
  // The same mask as take(): an unread "writer gone" notification must not keep the waitset triggered
  // while the take ignores it (a busy loop until the peer returns).
  const dds_entity_t cond = dds_create_readcondition(reader, kTakeMask);
  if (cond < 0) return Status::error(StatusCode::kUnavailable, "dds_create_readcondition: %s", dds_strretcode(cond));
  conditions_[num_conditions_++] = cond;
  const dds_return_t rc = dds_waitset_attach(waitset_, cond, 1);
  if (rc != DDS_RETCODE_OK)
    return Status::error(StatusCode::kUnavailable, "dds_waitset_attach: %s", dds_strretcode(rc));
  return Status::ok();
}

WaitSet::Woke WaitSet::wait(std::int64_t timeout_ns) {
  dds_attach_t xs[kMaxConditions + 1];
  const dds_return_t n = dds_waitset_wait(waitset_, xs, kMaxConditions + 1, timeout_ns);
  if (n < 0) return Woke::kError;
  bool data = false, woken = false;
  for (dds_return_t i = 0; i < n && i <= kMaxConditions; ++i) {
    if (xs[i] == 0) {
      woken = true;  // the guard (attached with 0)
    } else {
      data = true;
    }
  }
  if (woken) dds_set_guardcondition(guard_, false);  // one wake per wake(), not a spinning wait-set
  return data ? Woke::kData : Woke::kTimeoutOrWake;
}

void WaitSet::wake() { dds_set_guardcondition(guard_, true); }

bool WaitSet::woken() const {
  bool triggered = false;
  return dds_read_guardcondition(guard_, &triggered) == DDS_RETCODE_OK && triggered;
}

}  // namespace pointact::dds

#include "lscal/acquire/trigger_output.h"

#include <thread>

#include "lscal/acquire/capture.h"

namespace lscal::acquire {

DeviceState TriggerOutput::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

uint64_t TriggerOutput::pulses() const {
  std::lock_guard lock(mutex_);
  return pulses_;
}

Status TriggerOutput::open() {
  std::lock_guard lock(mutex_);
  if (state_ != DeviceState::kClosed) return refused(name_, state_, DeviceOperation::kOpen);
  Status s = do_open();
  if (!s) return s.error().with_context(name_);
  s = do_set_active(false);
  if (!s) {
    (void)do_close();
    return s.error().with_context(name_);
  }
  state_ = DeviceState::kOpen;
  pulses_ = 0;
  return Status::ok();
}

Status TriggerOutput::close() {
  std::lock_guard lock(mutex_);
  if (state_ == DeviceState::kClosed) return Status::ok();
  Status inactive = do_set_active(false);
  Status closed = do_close();
  state_ = DeviceState::kClosed;
  if (!inactive) return inactive.error().with_context(name_);
  if (!closed) return closed.error().with_context(name_);
  return Status::ok();
}

Expected<TriggerPulse> TriggerOutput::pulse() {
  std::lock_guard lock(mutex_);
  // A trigger output has no Configured/Streaming states: open is all it needs.
  if (state_ != DeviceState::kOpen) return refused(name_, state_, DeviceOperation::kTrigger);
  TriggerPulse p;
  p.sequence = pulses_ + 1;
  p.rising_edge_ns = monotonic_now_ns();
  Status s = do_set_active(true);
  if (!s) return s.error().with_context(name_);
  std::this_thread::sleep_for(width_);
  s = do_set_active(false);
  if (!s) return s.error().with_context(name_ + " (line may be stuck active)");
  pulses_ = p.sequence;
  return p;
}

}  // namespace lscal::acquire

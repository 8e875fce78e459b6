#include "lscal/acquire/camera_device.h"

namespace lscal::acquire {

CameraDevice::CameraDevice(std::string name, size_t queue_capacity)
    : name_(std::move(name)), queue_capacity_(queue_capacity == 0 ? 1 : queue_capacity) {}

DeviceState CameraDevice::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

Status CameraDevice::run_operation(DeviceOperation operation, const std::function<Status()>& hook) {
  std::lock_guard op_lock(operation_mutex_);
  DeviceState current;
  {
    std::lock_guard lock(mutex_);
    current = state_;
    // After control is lost only stop and close are useful; open (allowed only when Closed)
    // reconnects to a device that came back, and clears the loss.
    if (control_lost_ && operation != DeviceOperation::kStop && operation != DeviceOperation::kClose &&
        operation != DeviceOperation::kOpen)
      return control_lost_->with_context(std::string("cannot ") + to_string(operation));
  }
  const Transition t = transition(current, operation);
  if (!t.allowed) return refused(name_, current, operation);
  Status status = hook();
  if (!status) {
    const Error& e = status.error();
    // Keep messages that already name the device as they are.
    return e.message.rfind(name_, 0) == 0 ? status : Status(e.with_context(name_));
  }
  std::lock_guard lock(mutex_);
  state_ = t.next;
  if (t.next != DeviceState::kStreaming) completed_.notify_all();
  return Status::ok();
}

Status CameraDevice::open() {
  return run_operation(DeviceOperation::kOpen, [this] {
    {
      std::lock_guard lock(mutex_);
      control_lost_.reset();
      queue_.clear();
      stats_ = {};
    }
    return do_open();
  });
}

Status CameraDevice::start() {
  return run_operation(DeviceOperation::kStart, [this] {
    {
      std::lock_guard lock(mutex_);
      queue_.clear();
      overflow_run_ = 0;
      overflow_gap_cause_.clear();
    }
    return do_start();
  });
}

Status CameraDevice::stop() {
  return run_operation(DeviceOperation::kStop, [this] { return state() == DeviceState::kStreaming ? do_stop() : Status::ok(); });
}

Status CameraDevice::close() {
  return run_operation(DeviceOperation::kClose, [this]() -> Status {
    const DeviceState s = state();
    Status stopped = s == DeviceState::kStreaming ? do_stop() : Status::ok();
    Status closed = s == DeviceState::kClosed ? Status::ok() : do_close();
    return stopped ? closed : stopped;
  });
}

Expected<Capture> CameraDevice::next_capture(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (state_ != DeviceState::kStreaming && queue_.empty()) return refused(name_, state_, DeviceOperation::kNextCapture);
  const auto ready = [this] { return !queue_.empty() || control_lost_.has_value() || state_ != DeviceState::kStreaming; };
  bool got = completed_.wait_for(lock, timeout, ready);
  while (!got) {
    // The backend is asked without mutex_: it delivers from its own threads.
    lock.unlock();
    const bool owed = do_buffer_overdue();
    lock.lock();
    if (!owed) break;
    got = completed_.wait_for(lock, std::chrono::milliseconds(20), ready);
  }
  if (!queue_.empty()) {
    Capture c = std::move(queue_.front());
    queue_.pop_front();
    return c;
  }
  if (control_lost_) return *control_lost_;
  if (!got) {
    return device_error(ErrorCode::kTimeout, "no buffer completed within " + std::to_string(timeout.count()) +
                                                 " ms (is the trigger wired and the camera streaming?)");
  }
  return refused(name_, state_, DeviceOperation::kNextCapture);
}

size_t CameraDevice::discard_pending() {
  std::lock_guard lock(mutex_);
  const size_t n = queue_.size();
  queue_.clear();
  return n;
}

CaptureStats CameraDevice::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

std::optional<Error> CameraDevice::control_lost() const {
  std::lock_guard lock(mutex_);
  return control_lost_;
}

std::optional<Capture> CameraDevice::try_next_capture() {
  std::lock_guard lock(mutex_);
  if (queue_.empty()) return std::nullopt;
  Capture c = std::move(queue_.front());
  queue_.pop_front();
  return c;
}

void CameraDevice::deliver(Capture capture) {
  std::lock_guard lock(mutex_);
  switch (capture.status) {
    case CaptureStatus::kOk: ++stats_.delivered; break;
    case CaptureStatus::kMissingPackets: ++stats_.missing_packets; break;
    case CaptureStatus::kTimeout: ++stats_.timeouts; break;
    case CaptureStatus::kSizeMismatch: ++stats_.size_mismatches; break;
    case CaptureStatus::kAborted: ++stats_.aborted; break;
    case CaptureStatus::kFailed: ++stats_.other_failures; break;
  }
  // A failed buffer never carries pixels, whatever the backend left in it.
  if (!capture.ok()) capture.image.release();
  if (queue_.size() >= queue_capacity_) {
    ++stats_.overflowed;
    // The next capture queued tells the consumer how many went before it, and the gap before them.
    ++overflow_run_;
    if (overflow_gap_cause_.empty()) overflow_gap_cause_ = std::move(capture.gap_cause);
    return;
  }
  if (overflow_run_ > 0) {
    capture.overflowed_before = overflow_run_;
    if (capture.gap_cause.empty()) capture.gap_cause = std::move(overflow_gap_cause_);
    overflow_run_ = 0;
    overflow_gap_cause_.clear();
  }
  queue_.push_back(std::move(capture));
  completed_.notify_all();
}

void CameraDevice::count_trigger() {
  std::lock_guard lock(mutex_);
  ++stats_.triggers;
}

void CameraDevice::report_control_lost(const Error& error) {
  std::lock_guard lock(mutex_);
  if (!control_lost_) control_lost_ = Error(ErrorCode::kUnavailable, name_ + ": control lost: " + error.message);
  completed_.notify_all();
}

}  // namespace lscal::acquire

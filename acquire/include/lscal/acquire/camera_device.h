// The part every camera shares (libcamera style): non-virtual public methods check the state
// table (device_state.h), keep the buffer accounting and hand out completed buffers; backends
// implement the protected do_*() hooks and complete buffers asynchronously, from their own
// threads, through deliver().
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "lscal/acquire/capture.h"
#include "lscal/acquire/device_state.h"
#include "lscal/calib/core/expected.h"

namespace lscal::acquire {

class CameraDevice {
 public:
  CameraDevice(const CameraDevice&) = delete;
  CameraDevice& operator=(const CameraDevice&) = delete;
  virtual ~CameraDevice() = default;  // derived classes call close() in their destructors

  // e.g. "line_camera (aravis 127.0.0.1)"; prefixes every error of this device.
  const std::string& name() const { return name_; }
  DeviceState state() const;

  Status open();
  Status start();
  Status stop();
  Status close();

  // The next completed buffer, good or failed (failed ones carry no image), in completion order.
  // Errors: kTimeout if none completed within `timeout`; kUnavailable once control of the device
  // is lost (after the buffers that completed before). A buffer the backend owes past its due
  // time (do_buffer_overdue()) is waited for beyond `timeout`.
  Expected<Capture> next_capture(std::chrono::milliseconds timeout);
  // The oldest completed buffer if one is queued now, without waiting (not even for one owed).
  std::optional<Capture> try_next_capture();

  // Drops completed buffers not yet taken (e.g. stale frames before a new trigger).
  size_t discard_pending();

  CaptureStats stats() const;
  // The transport's counters (do_transport_stats(); zero for backends without a transport).
  TransportStats transport_stats() const { return do_transport_stats(); }
  // Set when the backend detected that the device went away (cable, power, heartbeat). Then
  // every operation but stop and close is refused; close() and open() again reconnect to a
  // device that came back (open clears the loss).
  std::optional<Error> control_lost() const;

 protected:
  CameraDevice(std::string name, size_t queue_capacity);

  virtual Status do_open() = 0;
  virtual Status do_start() = 0;
  virtual Status do_stop() = 0;  // must not return before no more deliver() calls can happen
  virtual Status do_close() = 0;
  // True while the backend owes a buffer whose completion time has come (a simulated camera
  // rendering it). Its cost is the host's, not the camera's latency, so next_capture() waits for
  // it instead of timing out: a loaded machine never turns into a late or missing buffer. Real
  // backends do not know of a buffer before it completes and keep the default.
  virtual bool do_buffer_overdue() const { return false; }
  // Thread-safe; called from any thread, also while streaming.
  virtual TransportStats do_transport_stats() const { return {}; }

  // For the derived interfaces' configure()/trigger(): checks the table, runs `hook`, and moves
  // to the next state if it succeeded. Errors of the hook get the device name prefixed.
  Status run_operation(DeviceOperation operation, const std::function<Status()>& hook);

  // Called by backends, from any thread.
  void deliver(Capture capture);
  void report_control_lost(const Error& error);
  void count_trigger();
  Error device_error(ErrorCode code, const std::string& message) const { return {code, name_ + ": " + message}; }

 private:
  const std::string name_;
  const size_t queue_capacity_;
  mutable std::mutex mutex_;  // guards everything below
  std::condition_variable completed_;
  DeviceState state_ = DeviceState::kClosed;
  std::deque<Capture> queue_;
  CaptureStats stats_;
  uint64_t overflow_run_ = 0;         // captures dropped since the last one queued
  std::string overflow_gap_cause_;    // the gap cause a dropped capture carried
  std::optional<Error> control_lost_;
  // Serialises the operations themselves, so that hooks run without holding mutex_ (backends
  // deliver() from their threads while do_stop() waits for them).
  std::mutex operation_mutex_;
};

}  // namespace lscal::acquire

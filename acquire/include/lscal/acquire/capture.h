// What a camera delivers: one image (a line-scan capture of N lines, or a frame) with its
// timestamps and status, and the counters a device keeps about its buffers.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace lscal::acquire {

enum class CaptureStatus {
  kOk,
  kMissingPackets,  // GigE Vision: packets lost (and not resent)
  kTimeout,         // the device started a buffer but did not complete it in time
  kSizeMismatch,    // payload size differs from the negotiated format
  kAborted,         // acquisition stopped while the buffer was in flight
  kFailed,          // any other device-reported failure
};
const char* to_string(CaptureStatus status);

// Monotonic host clock (CLOCK_MONOTONIC, the clock V4L2 and libgpiod v1 event timestamps use), ns.
int64_t monotonic_now_ns();

struct Capture {
  CaptureStatus status = CaptureStatus::kOk;
  std::string detail;            // why a failed capture failed
  cv::Mat image;                 // CV_8UC1 or CV_16UC1; empty unless status == kOk
  uint64_t sequence = 0;         // per-device counter (GigE frame id / V4L2 sequence), unwrapped
  int64_t device_timestamp_ns = 0;  // the camera's own clock (0 if none)
  int64_t host_timestamp_ns = 0;    // monotonic_now_ns() when the buffer completed on the host
  // The trigger pulse this capture answers, where the backend can know it (simulated, replay);
  // real cameras do not report it, and stereo pairing then relies on timestamps alone.
  std::optional<uint64_t> trigger_sequence;

  bool ok() const { return status == CaptureStatus::kOk; }
};

// Buffer accounting. Every completed buffer is counted exactly once in delivered or one of the
// failure counters; overflowed counts good buffers the consumer did not take in time.
struct CaptureStats {
  uint64_t delivered = 0;
  uint64_t missing_packets = 0;
  uint64_t timeouts = 0;
  uint64_t size_mismatches = 0;
  uint64_t aborted = 0;
  uint64_t other_failures = 0;
  uint64_t overflowed = 0;
  uint64_t triggers = 0;

  uint64_t failed() const { return missing_packets + timeouts + size_mismatches + aborted + other_failures; }
};

}  // namespace lscal::acquire

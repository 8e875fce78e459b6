#include "lscal/acquire/capture.h"

#include <chrono>

namespace lscal::acquire {

const char* to_string(CaptureStatus status) {
  switch (status) {
    case CaptureStatus::kOk: return "ok";
    case CaptureStatus::kMissingPackets: return "missing packets";
    case CaptureStatus::kTimeout: return "timeout";
    case CaptureStatus::kSizeMismatch: return "size mismatch";
    case CaptureStatus::kAborted: return "aborted";
    case CaptureStatus::kFailed: return "failed";
  }
  return "?";
}

int64_t monotonic_now_ns() {
  // steady_clock is CLOCK_MONOTONIC with libstdc++ on Linux.
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::optional<int64_t> device_time_on_host_clock(const Capture& c, int64_t window_ns) {
  if (c.device_timestamp_ns <= 0 || c.host_timestamp_ns <= 0) return std::nullopt;
  auto within = [&](int64_t t) { return t <= c.host_timestamp_ns && c.host_timestamp_ns - t <= window_ns; };
  if (within(c.device_timestamp_ns)) return c.device_timestamp_ns;
  const int64_t realtime_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  const int64_t on_monotonic = c.device_timestamp_ns - (realtime_ns - monotonic_now_ns());
  if (within(on_monotonic)) return on_monotonic;
  return std::nullopt;
}

}  // namespace lscal::acquire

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

}  // namespace lscal::acquire

// Replay of a recorded session: the session reader (lscal/calib/session.h, in progress) turns a
// session directory into this list, so replay does not define a session format of its own.
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <vector>

#include "lscal/calib/expected.h"

namespace lscal::acquire {

struct ReplayEntry {
  std::filesystem::path frame_image;  // image file cv::imread can read (PNG, 8 or 16 bit)
  std::filesystem::path line_image;   // the line-scan capture, one row per line
  // Recorded metadata, passed through to the replayed captures.
  uint64_t trigger_sequence = 0;
  int64_t line_device_timestamp_ns = 0;
  int64_t frame_device_timestamp_ns = 0;
};

// The entries in order; both replay cameras of a rig share one and advance through it on each
// trigger, so entry k's line image and frame image come out for trigger k.
class ReplaySource {
 public:
  explicit ReplaySource(std::vector<ReplayEntry> entries) : entries_(std::move(entries)) {}
  // Fails naming the first entry whose file is missing.
  Status check() const;
  size_t size() const { return entries_.size(); }
  // Entry for the trigger with 1-based `sequence`; nullopt past the end.
  std::optional<ReplayEntry> entry(uint64_t sequence) const;

 private:
  std::vector<ReplayEntry> entries_;
};

}  // namespace lscal::acquire

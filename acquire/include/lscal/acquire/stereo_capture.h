// One trigger -> one line-scan capture + one frame image.
//
// Pairing rules (a buffer is never paired with the wrong trigger):
//  * the trigger is a pulse on the trigger output (both cameras wired to it), or, without one,
//    the line camera's software trigger with the frame camera free running;
//  * the line capture must complete after the trigger and within line_timeout; its device
//    sequence must be the one expected for this trigger (one per trigger since the first pair),
//    and its trigger_sequence, where the backend knows it, must equal the trigger's;
//  * a triggered frame likewise (frame_timeout); a free-running frame is the one whose timestamp
//    is nearest the trigger time, accepted if within max_free_running_skew;
//  * anything else (a buffer from an earlier trigger that came late, a failed buffer, a missing
//    one) is reported in the incidents and counters and discarded; the pair then fails.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "lscal/acquire/capture.h"
#include "lscal/acquire/frame_camera_device.h"
#include "lscal/acquire/line_scan_camera_device.h"
#include "lscal/acquire/trigger_output.h"
#include "lscal/calib/core/expected.h"
#include "lscal/calib/core/limits.h"

namespace lscal::acquire {

enum class FrameSync {
  kTriggered,            // the frame camera exposes on the trigger pulse
  kFreeRunningNearest,   // pick the frame nearest the trigger time
};

struct StereoCaptureOptions {
  FrameSync frame_sync = FrameSync::kTriggered;
  // Trigger to completed line capture (the GigE fake needs ~20 ms, up to 100 ms).
  std::chrono::milliseconds line_timeout{500};
  // Trigger to a triggered frame's timestamp.
  std::chrono::milliseconds frame_timeout{500};
  // Free running: max |frame timestamp - trigger time| (e.g. half a frame period).
  std::chrono::milliseconds max_free_running_skew{25};

  // In milliseconds; check() and lscald's config (capture.*_ms) use them.
  static constexpr Limits kTimeoutMsLimits = Limits::closed(1, 600000);
  static constexpr Limits kSkewMsLimits = Limits::closed(1, 10000);
  Status check() const;
};

struct StereoPair {
  uint64_t trigger_sequence = 0;
  int64_t trigger_ns = 0;        // monotonic time of the trigger
  Capture line;
  Capture frame;
  int64_t line_latency_ns = 0;   // line.host_timestamp_ns - trigger_ns
  int64_t frame_skew_ns = 0;     // frame.host_timestamp_ns - trigger_ns (signed when free running)
};

enum class IncidentKind { kStale, kWrongTrigger, kFailedBuffer, kMissing, kSkewTooLarge };
const char* to_string(IncidentKind kind);

struct StereoIncident {
  IncidentKind kind = IncidentKind::kMissing;
  std::string camera;            // "line" or "frame"
  uint64_t trigger_sequence = 0; // the trigger being paired when it happened
  std::string detail;
};

struct StereoStats {
  uint64_t triggers = 0;
  uint64_t pairs = 0;
  uint64_t failed_pairs = 0;
  uint64_t discarded_buffers = 0;
};

class StereoCapture {
 public:
  // The devices must be streaming; `trigger` may be null (software trigger, free-running frame).
  // `camera_trigger_base`: the trigger output's pulses before the cameras (re)started, e.g. a
  // scan's between two stereo captures: a camera numbers its triggers from 1 after them.
  StereoCapture(LineScanCameraDevice& line, FrameCameraDevice& frame, TriggerOutput* trigger,
                StereoCaptureOptions options, uint64_t camera_trigger_base = 0);

  // Triggers once and pairs. Errors: kTimeout (a capture missing or late), kDegenerate (free-running
  // skew too large), kIo (a failed buffer), kUnavailable (control lost), kInvalidArgument (setup).
  Expected<StereoPair> capture();

  const StereoStats& stats() const { return stats_; }
  const std::vector<StereoIncident>& incidents() const { return incidents_; }

 private:
  struct Fired {
    uint64_t sequence;
    int64_t time_ns;
  };
  Expected<Fired> fire();
  Expected<Capture> take_triggered(CameraDevice& camera, const char* which, const Fired& fired,
                                   std::optional<uint64_t>& expected_sequence, std::chrono::milliseconds timeout);
  Expected<Capture> take_nearest(const Fired& fired);
  void incident(IncidentKind kind, const char* camera, uint64_t trigger, std::string detail);

  LineScanCameraDevice& line_;
  FrameCameraDevice& frame_;
  TriggerOutput* trigger_;
  StereoCaptureOptions options_;
  const uint64_t trigger_base_;  // camera_trigger_base
  uint64_t software_triggers_ = 0;
  std::optional<uint64_t> next_line_sequence_;
  std::optional<uint64_t> next_frame_sequence_;
  std::deque<Capture> recent_frames_;  // free running: frames around the last trigger
  StereoStats stats_;
  std::vector<StereoIncident> incidents_;
};

}  // namespace lscal::acquire

#include "lscal/acquire/stereo_capture.h"

#include <cstdlib>
#include <limits>
#include <tuple>

namespace lscal::acquire {

namespace {
int64_t to_ns(std::chrono::milliseconds ms) { return std::chrono::duration_cast<std::chrono::nanoseconds>(ms).count(); }
std::string ms_text(int64_t ns) { return std::to_string(static_cast<double>(ns) / 1e6) + " ms"; }
}  // namespace

const char* to_string(IncidentKind kind) {
  switch (kind) {
    case IncidentKind::kStale: return "stale";
    case IncidentKind::kWrongTrigger: return "wrong trigger";
    case IncidentKind::kFailedBuffer: return "failed buffer";
    case IncidentKind::kMissing: return "missing";
    case IncidentKind::kSkewTooLarge: return "skew too large";
  }
  return "?";
}

Status StereoCaptureOptions::check() const {
  for (auto [field, ms, limits] : {std::tuple{"line_timeout_ms", line_timeout, kTimeoutMsLimits},
                                   std::tuple{"frame_timeout_ms", frame_timeout, kTimeoutMsLimits},
                                   std::tuple{"max_free_running_skew_ms", max_free_running_skew, kSkewMsLimits}})
    if (Status s = limits.check(std::string("stereo capture: ") + field, static_cast<double>(ms.count())); !s) return s;
  return Status::ok();
}

StereoCapture::StereoCapture(LineScanCameraDevice& line, FrameCameraDevice& frame, TriggerOutput* trigger,
                             StereoCaptureOptions options, uint64_t camera_trigger_base)
    : line_(line), frame_(frame), trigger_(trigger), options_(options), trigger_base_(camera_trigger_base) {}

void StereoCapture::incident(IncidentKind kind, const char* camera, uint64_t trigger, std::string detail) {
  incidents_.push_back({kind, camera, trigger, std::move(detail)});
}

Expected<StereoCapture::Fired> StereoCapture::fire() {
  if (trigger_ != nullptr) {
    auto p = trigger_->pulse();
    if (!p) return p.error();
    return Fired{p->sequence, p->rising_edge_ns};
  }
  const int64_t t = monotonic_now_ns();
  Status s = line_.trigger();
  if (!s) return s.error();
  return Fired{++software_triggers_, t};
}

Expected<Capture> StereoCapture::take_triggered(CameraDevice& camera, const char* which, const Fired& fired,
                                                std::optional<uint64_t>& expected_sequence,
                                                std::chrono::milliseconds timeout) {
  const int64_t deadline = fired.time_ns + to_ns(timeout);
  while (true) {
    const int64_t now = monotonic_now_ns();
    const int64_t left_ms = deadline > now ? (deadline - now + 999999) / 1000000 : 0;
    auto c = camera.next_capture(std::chrono::milliseconds(left_ms));
    if (!c) {
      if (c.error().code != ErrorCode::kTimeout) return c.error();
      incident(IncidentKind::kMissing, which, fired.sequence, c.error().message);
      return Error(ErrorCode::kTimeout, std::string(which) + " capture for trigger " + std::to_string(fired.sequence) +
                                            " missing or late: none within " + std::to_string(timeout.count()) + " ms");
    }
    const Capture& got = *c;
    // Older than the trigger, or numbered before the one this trigger should produce: it answers
    // an earlier trigger (it came late); never pair it.
    const bool before = got.host_timestamp_ns < fired.time_ns;
    const bool old_sequence = expected_sequence && got.sequence < *expected_sequence;
    if (before || old_sequence) {
      ++stats_.discarded_buffers;
      incident(IncidentKind::kStale, which, fired.sequence,
               "buffer " + std::to_string(got.sequence) + (before ? " completed before the trigger" : " is numbered before the expected " + std::to_string(*expected_sequence)));
      continue;
    }
    // The cameras number the triggers since they (re)started: the output's pulses before
    // (camera_trigger_base) are not theirs.
    const uint64_t camera_trigger = fired.sequence - trigger_base_;
    if (got.trigger_sequence && *got.trigger_sequence != camera_trigger) {
      ++stats_.discarded_buffers;
      incident(IncidentKind::kWrongTrigger, which, fired.sequence,
               "buffer answers trigger " + std::to_string(*got.trigger_sequence + trigger_base_));
      if (*got.trigger_sequence < camera_trigger) continue;
      return Error(ErrorCode::kInternal, std::string(which) + " capture answers trigger " +
                                             std::to_string(*got.trigger_sequence + trigger_base_) + ", after the current " +
                                             std::to_string(fired.sequence) + ": trigger counters out of step");
    }
    // It belongs to this trigger: whatever happens, the next trigger's buffer comes after it.
    expected_sequence = got.sequence + 1;
    if (!got.ok()) {
      ++stats_.discarded_buffers;
      incident(IncidentKind::kFailedBuffer, which, fired.sequence, std::string(to_string(got.status)) + ": " + got.detail);
      return Error(ErrorCode::kIo, std::string(which) + " capture for trigger " + std::to_string(fired.sequence) +
                                       " failed (" + to_string(got.status) + ")");
    }
    return std::move(*c);
  }
}

Expected<Capture> StereoCapture::take_nearest(const Fired& fired) {
  // Collect frames until one is past the trigger; the nearest is that one or the last before.
  const int64_t deadline = fired.time_ns + to_ns(options_.frame_timeout);
  bool past = false;
  while (!past) {
    for (const auto& f : recent_frames_) past = past || f.host_timestamp_ns >= fired.time_ns;
    if (past) break;
    const int64_t now = monotonic_now_ns();
    const int64_t left_ms = deadline > now ? (deadline - now + 999999) / 1000000 : 0;
    auto c = frame_.next_capture(std::chrono::milliseconds(left_ms));
    if (!c) {
      if (c.error().code != ErrorCode::kTimeout) return c.error();
      incident(IncidentKind::kMissing, "frame", fired.sequence, c.error().message);
      return Error(ErrorCode::kTimeout, "frame camera delivered no frame after trigger " +
                                            std::to_string(fired.sequence) + " within " +
                                            std::to_string(options_.frame_timeout.count()) + " ms");
    }
    if (!c->ok()) {
      ++stats_.discarded_buffers;
      incident(IncidentKind::kFailedBuffer, "frame", fired.sequence, std::string(to_string(c->status)) + ": " + c->detail);
      continue;
    }
    recent_frames_.push_back(std::move(*c));
  }
  size_t best = 0;
  int64_t best_abs = std::numeric_limits<int64_t>::max();
  for (size_t i = 0; i < recent_frames_.size(); ++i) {
    const int64_t d = std::llabs(recent_frames_[i].host_timestamp_ns - fired.time_ns);
    if (d < best_abs) {
      best_abs = d;
      best = i;
    }
  }
  Capture chosen = recent_frames_[best];
  // Keep only frames after the chosen one: a frame is never used twice.
  recent_frames_.erase(recent_frames_.begin(), recent_frames_.begin() + static_cast<std::ptrdiff_t>(best) + 1);
  if (best_abs > to_ns(options_.max_free_running_skew)) {
    incident(IncidentKind::kSkewTooLarge, "frame", fired.sequence, "nearest frame is " + ms_text(best_abs) + " away");
    return Error(ErrorCode::kDegenerate, "nearest frame to trigger " + std::to_string(fired.sequence) + " is " +
                                             ms_text(best_abs) + " away (max_free_running_skew " +
                                             std::to_string(options_.max_free_running_skew.count()) + " ms)");
  }
  return chosen;
}

Expected<StereoPair> StereoCapture::capture() {
  Status valid = options_.check();
  if (!valid) return valid.error();
  if (line_.state() != DeviceState::kStreaming || frame_.state() != DeviceState::kStreaming)
    return Error(ErrorCode::kInvalidArgument, "stereo capture: both cameras must be streaming");
  if (trigger_ == nullptr && options_.frame_sync == FrameSync::kTriggered)
    return Error(ErrorCode::kInvalidArgument,
                 "stereo capture: a triggered frame camera needs a trigger output (or use free-running frames)");
  if (options_.frame_sync == FrameSync::kFreeRunningNearest) {
    // Frames long before this trigger cannot be the nearest: keep the latest one only.
    while (true) {
      auto c = frame_.next_capture(std::chrono::milliseconds(0));
      if (!c) break;
      if (c->ok()) recent_frames_.push_back(std::move(*c));
    }
    while (recent_frames_.size() > 1) recent_frames_.pop_front();
  }

  auto fired = fire();
  if (!fired) return fired.error();
  ++stats_.triggers;
  auto fail = [&](Error e) -> Expected<StereoPair> {
    ++stats_.failed_pairs;
    return e;
  };

  auto line = take_triggered(line_, "line", *fired, next_line_sequence_, options_.line_timeout);
  if (!line) {
    // Still consume this trigger's frame, so that it cannot be paired with the next trigger.
    if (options_.frame_sync == FrameSync::kTriggered) (void)take_triggered(frame_, "frame", *fired, next_frame_sequence_, options_.frame_timeout);
    return fail(line.error());
  }
  auto frame = options_.frame_sync == FrameSync::kTriggered
                   ? take_triggered(frame_, "frame", *fired, next_frame_sequence_, options_.frame_timeout)
                   : take_nearest(*fired);
  if (!frame) return fail(frame.error());

  StereoPair pair;
  pair.trigger_sequence = fired->sequence;
  pair.trigger_ns = fired->time_ns;
  pair.line = std::move(*line);
  pair.frame = std::move(*frame);
  pair.line_latency_ns = pair.line.host_timestamp_ns - pair.trigger_ns;
  pair.frame_skew_ns = pair.frame.host_timestamp_ns - pair.trigger_ns;
  ++stats_.pairs;
  return pair;
}

}  // namespace lscal::acquire

// Replay of a recorded scan (lscal/calib/session/scan_directory.h, the recorded form) through the
// replay cameras (factory.h: backend `replay` with BackendContext::scan_replay set), so that a
// replayed scan goes through record_scan (scan_recorder.h) as a live one does:
//
// - the line camera, free running, streams the scan in buffers of lines_per_buffer() lines: its
//   k-th buffer (1-based since start) is the k-th buffer of the scan the host received, numbered
//   as the recorder numbered it (sequence = line / lines_per_buffer() + 1) and stamped with its
//   recorded time (a chunk's first and last line carry the recorded times, the buffers between
//   them the times interpolated). Lines lost as "missing packets" (or as another camera status:
//   "timeout", "aborted", ...) come as buffers failed with that status; any other loss ("frame-id
//   gap", the host's "ring full") as sequence numbers the stream skips. So record_scan finds
//   every loss where it was.
//   An encoder scan (scan.json's clock kind "encoder") replays with the line camera configured
//   as it was recorded: trigger_selector LineStart on Line0..2 with the recording's
//   encoder_divider and encoder_um_per_tick (so its scan_line_clock() is the recorded clock and
//   record_scan takes it). No encoder drives it: the recording's buffer times stand in for the
//   encoder's edges (buffer k is exposed buffer_offset_ns(k) after the first), so the replay
//   keeps the recording's pace, speed changes included. check_line_config() refuses any other
//   configuration, naming the setting and the recorded value to give it.
// - the frame camera, triggered, answers the k-th pulse with the frame recorded at trigger line
//   first_trigger() + (k - 1) * trigger_every(), stamped with its recorded time, or with a failed
//   buffer when no frame was recorded at that line.
//
// Recorded with record_scan's options lines(), trigger_every(), first_trigger() and chunk_lines(),
// the replayed scan has the recorded chunks (lines, pixels, first and last times), frames (lines,
// pixels, times) and lost ranges. What a replay cannot make again: a loss of the host's own ("ring
// full": the disk fell behind) replays as a frame-id gap over the same lines; the end line is the
// replay's ("complete" once every line streamed), not the recording's.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "lscal/acquire/capture.h"
#include "lscal/acquire/line_scan_camera_device.h"
#include "lscal/calib/core/expected.h"
#include "lscal/calib/session/scan_directory.h"

namespace lscal::acquire {

class ScanReplaySource {
 public:
  // `scan`: a loaded recorded scan. `lines_per_buffer`: the line camera's buffer when it was
  // recorded (the session's lines_per_capture); a scan whose chunks and losses do not fall on
  // whole buffers of it (one written by other means) replays in buffers of their greatest common
  // divisor. `first_trigger`, `trigger_every`: the recording's, used when every recorded frame's
  // line fits them; else they come from the frames' lines (first frame, greatest common step).
  // Errors: a scan that is not recorded, an unreadable first frame.
  static Expected<std::shared_ptr<ScanReplaySource>> from_scan(ScanDirectory scan, int lines_per_buffer, int first_trigger = 0,
                                                               int trigger_every = 0);

  const ScanDirectory& scan() const { return scan_; }
  int lines_per_buffer() const { return per_buffer_; }
  int lines() const { return scan_.lines; }  // recorded and lost
  int first_trigger() const { return first_trigger_; }
  int trigger_every() const { return trigger_every_; }  // 0: no frames
  // The recorder's chunk size: scan.json's chunk_lines, else the largest recorded chunk (which
  // splits the stream at the same lines).
  int chunk_lines() const { return chunk_lines_; }
  // The recorded frames' size and depth (CV_8U or CV_16U); 0 x 0 without frames.
  cv::Size frame_size() const { return frame_size_; }
  int frame_depth() const { return frame_depth_; }

  // The line camera's configuration that replays this scan (check_line_config() takes it): as
  // wide as the scan, buffers of lines_per_buffer(), Mono8 or Mono16 by its significant bits;
  // an encoder scan LineStart on Line0 with the recorded encoder_divider and
  // encoder_um_per_tick (its scan_line_clock() is the recorded clock), a time scan free running
  // at the recorded line rate.
  LineScanConfig line_config() const;
  // The line camera's configuration that replays this scan: an encoder scan needs LineStart with
  // the recorded encoder_divider and encoder_um_per_tick, a time scan a camera that is not
  // encoder-triggered, both lines_per_capture = lines_per_buffer(). Errors name the setting, its
  // value and the recording's.
  Status check_line_config(const LineScanConfig& config) const;
  // When the line camera's k-th buffer (1-based) was exposed, after its first: the recorded
  // times (a failed buffer's interpolated from its neighbours'); nullopt past the scan's end.
  std::optional<int64_t> buffer_offset_ns(uint64_t k) const;

  // The line camera's k-th buffer (1-based): its lines, and the rest of it through
  // restamp_line(). Errors: past the scan's end, an unreadable chunk.
  Expected<cv::Mat> buffer_lines(uint64_t k) const;
  // The recorded numbering, time and status of the line camera's buffer for trigger k.
  void restamp_line(Capture& capture) const;
  // The frame recorded for the k-th trigger pulse. Errors: no frame was recorded at its line.
  Expected<cv::Mat> frame(uint64_t pulse) const;
  // The recorded time of the frame for trigger pulse `capture.trigger_sequence`.
  void restamp_frame(Capture& capture) const;

 private:
  struct Buffer {
    uint64_t sequence = 0;
    int first_line = 0;
    int chunk = -1;  // index into scan_.chunks; -1: a failed buffer
    CaptureStatus status = CaptureStatus::kOk;
    std::string cause;
    int64_t timestamp_ns = 0;
  };
  ScanReplaySource() = default;
  const Buffer* buffer(uint64_t k) const;
  const ScanTrigger* trigger_of(uint64_t pulse) const;

  ScanDirectory scan_;
  int per_buffer_ = 1;
  int first_trigger_ = 0, trigger_every_ = 0, chunk_lines_ = 1;
  cv::Size frame_size_;
  int frame_depth_ = 0;
  std::vector<Buffer> buffers_;  // the buffers the host received, in stream order
  std::vector<int64_t> offsets_ns_;  // buffer_offset_ns() of each of buffers_
  mutable std::mutex mutex_;     // the decoded chunk below (the cameras' threads)
  mutable int decoded_chunk_ = -1;
  mutable cv::Mat decoded_;
};

}  // namespace lscal::acquire

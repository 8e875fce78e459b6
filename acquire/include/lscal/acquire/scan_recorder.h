// Scan acquisition (issue 14): the line camera streams (free running at its line rate, or line-
// triggered by an encoder on Line0..2) while the frame camera is triggered over GPIO every N lines,
// each frame tagged with its line index; the stream goes to a recorded scan (ScanWriter,
// lscal/calib/session/scan_writer.h) through a bounded ring of chunks written on a thread of its
// own, so the stream never waits for the disk and memory stays flat however long the scan.
//
// Line numbering: line i of the scan is line i since the stream started, counted from the
// buffers' sequence numbers (GigE frame id / the simulator's), so a lost buffer leaves a gap at
// the right place. Every loss is recorded with its line range and cause: "missing packets" (a
// buffer that failed), "frame-id gap" (buffers the camera sent and the host never saw), "buffer
// underrun (Aravis had no free buffer)" (the driver dropped them: the receive side fell behind),
// "queue full (the recorder fell behind the camera)" (the camera device's queue dropped them:
// this thread fell behind), "ring full" (the disk fell behind the stream: chunks dropped rather
// than memory grown). The threads: the driver's stream thread receives packets only; the
// backend's receive thread copies each buffer out; the caller's thread assembles chunks and sends
// the trigger pulses; a disk thread of its own encodes and writes.
//
// Frame tags: the trigger pulse for line L is sent when the stream has delivered line L, and the
// frame is tagged L. On the simulated rig the frame shows the target at exactly line L; on a real
// rig the pulse lags the exposure by the line camera's delivery latency (one buffer), which is why
// buffers of few lines (lines_per_capture) keep the tag close. A frame camera that cannot be
// triggered (V4L2, external_trigger false) streams continuously instead: each pulse is paired with
// the frame whose timestamp (its exposure, on CLOCK_MONOTONIC: capture.h) is nearest the pulse's
// rising edge, within max_frame_skew; frames no pulse needs are dropped as they come (one is held
// at a time). Such a frame shows the target at its own exposure, up to half a frame period from
// line L, so it is recorded with its exposure_line too: the fractional scan line exposed at the
// frame's timestamp, from the line buffers' own timestamps or their arrivals (LineTimeline,
// line_timeline.h, with line_latency). A frame exposed outside the stream (more than a buffer before its first line or
// after its last) has no known line and is left out, with a note.
//
// Line clock: the writer's scan.json says what a line is, and it must be the camera's: a free-
// running camera records a time clock, an encoder-triggered one (TriggerSelector LineStart on
// Line0..2: one line per encoder_divider pulses) an encoder clock with the camera's divider
// (LineScanConfig::scan_line_clock() gives it); otherwise record_scan refuses, naming both.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>
#include <vector>

#include "lscal/acquire/frame_camera_device.h"
#include "lscal/acquire/line_scan_camera_device.h"
#include "lscal/acquire/trigger_output.h"
#include "lscal/calib/core/expected.h"
#include "lscal/calib/session/scan_writer.h"

namespace lscal::acquire {

struct ScanRecordOptions {
  int lines = 2400;          // lines to record (rounded up to whole buffers)
  int trigger_every = 200;   // a frame every N lines (0: no frames)
  int first_trigger = 100;   // the first frame's line
  int chunk_lines = 256;     // lines per chunk on disk
  size_t ring_chunks = 8;    // chunks waiting for the disk (memory: ring_chunks x chunk bytes)
  // zlib level of the chunks' PNGs (ScanWriter::set_chunk_compression): 1 compresses; 0 stores
  // them (~2 us of CPU per 2048-pixel line instead of 13-60: for line rates the encoder cannot keep
  // up with, at the cost of disk space and bandwidth). docs/acquire.md, "Measured figures".
  int chunk_compression = 1;
  std::chrono::milliseconds buffer_timeout{3000};  // no line buffer for this long: the scan fails
  // A continuously streaming frame camera: the largest |frame time - pulse time| paired (0: one
  // frame period of its negotiated frame rate).
  std::chrono::microseconds max_frame_skew{0};
  // The line camera's delivery latency: a buffer's arrival on the host after its last line's
  // exposure (readout + transfer; line_timeline.h). A streaming frame camera's frames get the scan
  // line exposed at their time from the camera's buffer timestamps, or, where those are not on a
  // host clock, from the least-delayed arrivals less this. lscald's static captures measure it for
  // a line camera triggered by the pulse (pose timestamps: line_buffer - trigger).
  std::chrono::microseconds line_latency{0};

  Status check() const;  // errors name the option
};

struct ScanRecordResult {
  int lines = 0;                  // lines covered (recorded + lost)
  int recorded_lines = 0;         // lines in chunks
  std::vector<ScanLoss> losses;   // each with its line range and cause
  int frames = 0;                 // frames recorded
  int frames_missing = 0;         // triggers whose frame did not come (or failed)
  size_t peak_ring = 0;           // most chunks waiting for the disk at once
  bool frames_by_timestamp = false;  // the frame camera streamed; frames paired with pulses by time
  double max_frame_skew_ms = 0;   // frames_by_timestamp: the largest |frame time - pulse time| paired
  // frames_by_timestamp: the largest |exposure line - pulse line| of the frames recorded (each
  // frame's trigger line carries its exposure_line, the line the motion estimate uses)
  double max_exposure_offset_lines = 0;
  double seconds = 0;             // from the first to the last line buffer
  std::string status;             // the end line's: "complete", or "failed: <why>"
  std::vector<std::string> notes; // e.g. a frame that failed, the disk error that ended the scan
  TransportStats transport;       // the line camera's at the end (underruns, missing packets, threads)
  int lost_lines() const;
};

// Records one scan into `writer`. The cameras must be configured and not streaming: the line
// camera free running or line-triggered (not kSoftware), the frame camera externally triggered
// by `trigger` (opened) or streaming continuously (external_trigger false: paired by timestamp). Both are started here and stopped before return. A failed disk write
// (full disk) ends the scan cleanly: what was written stays and loads; the result says why.
// Errors (nothing usable recorded): a device that refuses to start, no line buffer within
// buffer_timeout.
Expected<ScanRecordResult> record_scan(LineScanCameraDevice& line_camera, FrameCameraDevice& frame_camera,
                                       TriggerOutput& trigger, ScanWriter& writer, const ScanRecordOptions& options);

}  // namespace lscal::acquire

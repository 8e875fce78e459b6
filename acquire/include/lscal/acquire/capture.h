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

struct Capture;
// A capture's device timestamp on the host's monotonic clock, where the camera stamps on a host
// clock: CLOCK_MONOTONIC itself (the simulated cameras, V4L2), or CLOCK_REALTIME (a GigE camera
// synchronised to the host by PTP; Aravis's fake camera stamps the wall clock), recognised by the
// stamp lying within `window_ns` before the capture's host timestamp on that clock. nullopt: the
// camera's own clock, or none.
std::optional<int64_t> device_time_on_host_clock(const Capture& capture, int64_t window_ns = 1'000'000'000);

struct Capture {
  CaptureStatus status = CaptureStatus::kOk;
  std::string detail;            // why a failed capture failed
  cv::Mat image;                 // CV_8UC1 or CV_16UC1; empty unless status == kOk
  uint64_t sequence = 0;         // per-device counter (GigE frame id / V4L2 sequence), unwrapped
  // Timestamps, the one convention (the scan recorder's line_timeline.h builds on it):
  //  * a line camera's buffer: host_timestamp_ns = its arrival on the host, which is its last line's
  //    exposure plus the camera's delivery latency (readout + transfer) plus the host's delay;
  //  * a frame: host_timestamp_ns = its start of exposure on CLOCK_MONOTONIC (a V4L2 driver's
  //    start-of-exposure stamp, or its end-of-frame stamp less a frame period; a simulated camera's
  //    trigger or timer tick), so that a streaming frame camera's frame can be placed on the scan.
  int64_t device_timestamp_ns = 0;  // the camera's own clock (0 if none)
  int64_t host_timestamp_ns = 0;    // on the host's monotonic clock, as above
  // The trigger pulse this capture answers, where the backend can know it (simulated, replay);
  // real cameras do not report it, and stereo pairing then relies on timestamps alone.
  std::optional<uint64_t> trigger_sequence;
  // A gap in `sequence` before this capture (buffers the host never delivered), and why:
  // `gap_cause` is the backend's ("buffer underrun (...)" when the driver had no free buffer,
  // "socket buffer overflow (...)" when the kernel dropped their packets, "frame-id gap" when no
  // packet of them arrived; empty: unknown), and `overflowed_before` counts
  // the buffers just before this one that the device's queue dropped because the consumer did not
  // take them in time (CameraDevice::deliver; the last ones of the gap).
  std::string gap_cause;
  uint64_t overflowed_before = 0;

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

// The transport's own counters, where the backend has them (GigE Vision through Aravis:
// arv_stream_get_statistics and the stream's infos), and how its receive threads are scheduled.
// Zero / empty for backends without a network transport.
struct TransportStats {
  uint64_t completed_buffers = 0;  // buffers the driver completed (good or failed)
  uint64_t failures = 0;           // of those, failed (missing packets, timeouts, ...)
  uint64_t underruns = 0;          // packets of frames dropped because the driver had no free buffer
  uint64_t missing_frames = 0;     // frame-id gaps the driver saw (underruns included)
  uint64_t missing_packets = 0;    // packets never received
  uint64_t resend_requests = 0;    // packet resend requests sent to the camera
  uint64_t resent_packets = 0;     // packets the camera resent
  uint64_t received_packets = 0;
  uint64_t socket_drops = 0;       // packets the kernel dropped on the stream's UDP socket (its buffer was full)
  // "AF_PACKET ring" or "UDP socket": how the driver receives (socket_drops count only for the latter:
  // with the ring nothing reads the UDP socket, and its drops are every packet).
  std::string receive_path;
  // e.g. "SCHED_RR 20" or "SCHED_OTHER nice -10 (realtime refused)": what the driver's stream
  // thread and our receive thread actually run with, read back from the kernel.
  std::string stream_thread;
  std::string receive_thread;
  // The receive socket buffer asked for and the kernel's cap (net.core.rmem_max), bytes; 0: default.
  int64_t socket_buffer_requested = 0;
  int64_t socket_buffer_limit = 0;
};

}  // namespace lscal::acquire

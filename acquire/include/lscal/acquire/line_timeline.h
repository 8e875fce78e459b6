// When each line of a streamed scan was exposed, as far as the host can tell from the line
// camera's buffers, and so which (fractional) scan line was exposed at a given instant: the line a
// streaming frame camera's frame shows the target at (scan_recorder.h).
//
// Timestamps (the convention, capture.h): a line buffer's host_timestamp_ns is its arrival on the
// host; its last line was exposed `latency` before (the camera's readout and transfer), plus
// whatever the host and the link delayed it: never less, often milliseconds more (a late thread, a
// burst of buffers delivered at once). So a buffer's last line was exposed:
//  * at its camera's own timestamp, where the camera stamps on a host clock (device_time_on_host_clock,
//    capture.h: the simulated cameras; a PTP-synchronised GigE camera; Aravis's fake camera), taken
//    as the buffer's last line's exposure (as the simulators stamp it): no delay enters at all;
//  * with timestamps on a clock of the camera's own (a GigE camera's ticks), at
//    d_i + min_j (a_j - d_j) - latency over the `offset_window` buffers j either side of it (a:
//    arrival, d: device time): the camera's clock, put on the host's by its least-delayed buffer,
//    every other delay taken out (over a window of a second or so: the two clocks drift by ppm);
//  * without them, no later than e_i = min(a_i, e_{i+1} - (L_{i+1} - L_i) ns_per_line) - latency
//    (L: its last line; the camera exposes its lines no closer than ns_per_line apart, a free-running
//    one exactly that far, an encoder's any distance: 0): a late buffer is put back where the next
//    on-time one says it was; a gap (a lost or skipped buffer) changes nothing.
// line_at() interpolates linearly between the two buffers exposed around the instant, over the
// `window` buffers either side of it.
//
// At the ends: an instant before the first buffer's exposure or after the last's is extrapolated
// along the nearest pair of buffers by at most `max_extrapolation_lines` (one buffer's worth in the
// recorder); farther, or with fewer than two buffers, there is no line (nullopt): the stream did not
// cover that instant.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>

namespace lscal::acquire {

class LineTimeline {
 public:
  explicit LineTimeline(int64_t latency_ns = 0, double ns_per_line = 0, int window = 16, int offset_window = 256)
      : latency_ns_(latency_ns),
        ns_per_line_(ns_per_line > 0 ? ns_per_line : 0),
        window_(window < 2 ? 2 : window),
        offset_window_(offset_window < window_ ? window_ : offset_window) {}

  // The buffer whose last line is `last_line` arrived at `arrival_ns`, stamped `device_ns` by the
  // camera (0: none) — `on_host_clock` when that stamp is on CLOCK_MONOTONIC already — in stream
  // order; a buffer out of order is not added, a lost one simply absent (the lines keep their
  // numbers). Device stamps are used only while every buffer has increasing ones (of one kind).
  void add(double last_line, int64_t arrival_ns, int64_t device_ns = 0, bool on_host_clock = false);
  // The scan line (fractional) exposed at `t_ns` (monotonic ns); see the header comment for the ends.
  std::optional<double> line_at(int64_t t_ns, double max_extrapolation_lines) const;
  // line_at(t_ns) has all the buffers it will use: `window` buffers exposed after t_ns arrived.
  bool covers(int64_t t_ns) const;
  // Drops buffers no instant at or after t_ns needs (keeps `offset_window` before it): memory stays flat.
  void forget_before(int64_t t_ns);
  bool empty() const { return buffers_.empty(); }
  bool uses_device_timestamps() const { return device_clock_; }
  bool uses_host_clock_timestamps() const { return device_clock_ && host_clock_; }

 private:
  struct Buffer {
    double line;
    int64_t arrival_ns, device_ns;
  };
  const int64_t latency_ns_;
  const double ns_per_line_;
  const int window_, offset_window_;
  std::deque<Buffer> buffers_;
  bool device_clock_ = true, host_clock_ = true;
};

}  // namespace lscal::acquire

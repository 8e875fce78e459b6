// When each line of a streamed scan was exposed, as far as the host can tell from the line
// camera's buffers, and so which (fractional) scan line was exposed at a given instant: the line a
// streaming frame camera's frame shows the target at (scan_recorder.h).
//
// Timestamps (the convention, capture.h): a line buffer's host_timestamp_ns is its arrival on the
// host; its last line was exposed `latency` before (the camera's readout and the transfer). The host
// only ever delays an arrival (a late thread, a burst of buffers delivered at once), never advances
// it, so the buffers' exposure times lie on the lower convex hull of their (last line, arrival)
// points: a late buffer is above it. line_at() inverts that hull over the `window` buffers either
// side of the instant, linearly between its vertices (the line clock is steady over a window: a
// free-running camera's exactly, an encoder's at the belt's speed of those milliseconds).
//
// At the ends: an instant before the first buffer's exposure or after the last's is extrapolated
// along the nearest hull segment by at most `max_extrapolation_lines` (one buffer's worth in the
// recorder); farther, or with fewer than two buffers, there is no line (nullopt): the stream did
// not cover that instant.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>

namespace lscal::acquire {

class LineTimeline {
 public:
  explicit LineTimeline(int64_t latency_ns = 0, int window = 8) : latency_ns_(latency_ns), window_(window < 1 ? 1 : window) {}

  // The buffer whose last line is `last_line` arrived at `arrival_ns` (in stream order; a buffer
  // out of order or a lost one is simply not added: the lines keep their numbers).
  void add(double last_line, int64_t arrival_ns);
  // The scan line (fractional) exposed at `t_ns` (monotonic ns); see the header comment for the ends.
  std::optional<double> line_at(int64_t t_ns, double max_extrapolation_lines) const;
  // line_at(t_ns) has all the buffers it will use: `window` buffers exposed after t_ns arrived.
  bool covers(int64_t t_ns) const;
  // Drops buffers no instant at or after t_ns needs (keeps `window` before it): memory stays flat.
  void forget_before(int64_t t_ns);
  bool empty() const { return buffers_.empty(); }

 private:
  struct Buffer {
    double line;
    int64_t arrival_ns;
  };
  const int64_t latency_ns_;
  const int window_;
  std::deque<Buffer> buffers_;
};

}  // namespace lscal::acquire

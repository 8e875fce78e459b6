#include "lscal/acquire/line_timeline.h"

#include <algorithm>
#include <limits>
#include <vector>

namespace lscal::acquire {

namespace {
template <class Buffers>
std::ptrdiff_t first_arrived_at(const Buffers& buffers, int64_t a) {
  auto it = std::lower_bound(buffers.begin(), buffers.end(), a, [](const auto& b, int64_t v) { return b.arrival_ns < v; });
  return it - buffers.begin();
}
}  // namespace

void LineTimeline::add(double last_line, int64_t arrival_ns, int64_t device_ns, bool on_host_clock) {
  if (!buffers_.empty() && (last_line <= buffers_.back().line || arrival_ns < buffers_.back().arrival_ns)) return;
  if (device_ns <= 0 || (!buffers_.empty() && device_ns <= buffers_.back().device_ns)) device_clock_ = false;
  if (!on_host_clock) host_clock_ = false;
  buffers_.push_back({last_line, arrival_ns, device_ns});
}

bool LineTimeline::covers(int64_t t_ns) const {
  return static_cast<std::ptrdiff_t>(buffers_.size()) - first_arrived_at(buffers_, t_ns + latency_ns_) >= window_;
}

void LineTimeline::forget_before(int64_t t_ns) {
  const std::ptrdiff_t k = first_arrived_at(buffers_, t_ns + latency_ns_);
  const std::ptrdiff_t drop = std::max<std::ptrdiff_t>(0, k - offset_window_ - 1);
  buffers_.erase(buffers_.begin(), buffers_.begin() + drop);
}

std::optional<double> LineTimeline::line_at(int64_t t_ns, double max_extrapolation_lines) const {
  if (buffers_.size() < 2) return std::nullopt;
  const int64_t a = t_ns + latency_ns_;  // when a buffer whose last line was exposed at t_ns arrives, at the earliest
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(buffers_.size());
  const std::ptrdiff_t k = first_arrived_at(buffers_, a);
  const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(0, k - window_), hi = std::min<std::ptrdiff_t>(n, k + window_);
  auto at = [&](std::ptrdiff_t i) -> const Buffer& { return buffers_[static_cast<size_t>(i)]; };
  // e: each buffer's arrival had nothing delayed it, relative to a (doubles keep the nanoseconds).
  std::vector<double> e(static_cast<size_t>(hi - lo));
  if (device_clock_) {
    // host - camera clock: 0 on a host clock, else the least-delayed buffer's, less the latency
    int64_t offset = host_clock_ ? latency_ns_ : std::numeric_limits<int64_t>::max();
    if (!host_clock_)
      for (std::ptrdiff_t i = std::max<std::ptrdiff_t>(0, k - offset_window_); i < std::min<std::ptrdiff_t>(n, k + offset_window_); ++i)
        offset = std::min(offset, at(i).arrival_ns - at(i).device_ns);
    for (std::ptrdiff_t i = lo; i < hi; ++i) e[static_cast<size_t>(i - lo)] = static_cast<double>(at(i).device_ns + offset - a);
  } else {
    for (std::ptrdiff_t i = hi - 1; i >= lo; --i) {
      double v = static_cast<double>(at(i).arrival_ns - a);
      if (i + 1 < hi) v = std::min(v, e[static_cast<size_t>(i + 1 - lo)] - (at(i + 1).line - at(i).line) * ns_per_line_);
      e[static_cast<size_t>(i - lo)] = v;
    }
  }
  // The pair exposed around t_ns (e = 0), or the end pair to extrapolate along.
  size_t s = 0;
  while (s + 2 < e.size() && e[s + 1] < 0) ++s;
  if (e.size() < 2 || !(e[s + 1] > e[s])) return std::nullopt;
  const double l0 = at(lo + static_cast<std::ptrdiff_t>(s)).line, l1 = at(lo + static_cast<std::ptrdiff_t>(s) + 1).line;
  const double line = l0 - e[s] * (l1 - l0) / (e[s + 1] - e[s]);
  // Extrapolation is allowed only at the stream's own ends, and not far.
  const bool before = e.front() > 0, after = e.back() < 0;
  if ((before && (lo > 0 || l0 - line > max_extrapolation_lines)) || (after && (hi < n || line - l1 > max_extrapolation_lines)))
    return std::nullopt;
  return line;
}

}  // namespace lscal::acquire

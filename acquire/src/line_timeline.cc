#include "lscal/acquire/line_timeline.h"

#include <algorithm>
#include <vector>

namespace lscal::acquire {

namespace {
struct Point {
  double x, y;  // line, arrival (ns from a base, so that doubles keep the nanoseconds)
};
// > 0: a -> b -> c turns counter-clockwise (b is below the chord a-c: on the lower hull).
double turn(const Point& a, const Point& b, const Point& c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }
}  // namespace

void LineTimeline::add(double last_line, int64_t arrival_ns) {
  if (!buffers_.empty() && last_line <= buffers_.back().line) return;
  buffers_.push_back({last_line, arrival_ns});
}

bool LineTimeline::covers(int64_t t_ns) const {
  const int64_t a = t_ns + latency_ns_;
  auto it = std::lower_bound(buffers_.begin(), buffers_.end(), a, [](const Buffer& b, int64_t v) { return b.arrival_ns < v; });
  return buffers_.end() - it >= window_;
}

void LineTimeline::forget_before(int64_t t_ns) {
  const int64_t a = t_ns + latency_ns_;
  auto it = std::lower_bound(buffers_.begin(), buffers_.end(), a, [](const Buffer& b, int64_t v) { return b.arrival_ns < v; });
  const auto keep = std::min<std::ptrdiff_t>(it - buffers_.begin(), window_ + 1);
  buffers_.erase(buffers_.begin(), it - keep);
}

std::optional<double> LineTimeline::line_at(int64_t t_ns, double max_extrapolation_lines) const {
  if (buffers_.size() < 2) return std::nullopt;
  const int64_t a = t_ns + latency_ns_;  // the arrival of a buffer whose last line was exposed at t_ns
  auto it = std::lower_bound(buffers_.begin(), buffers_.end(), a, [](const Buffer& b, int64_t v) { return b.arrival_ns < v; });
  const std::ptrdiff_t k = it - buffers_.begin();
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(buffers_.size());
  const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(0, k - window_), hi = std::min<std::ptrdiff_t>(n, k + window_);
  const int64_t base = buffers_[static_cast<size_t>(lo)].arrival_ns;
  std::vector<Point> hull;
  for (std::ptrdiff_t i = lo; i < hi; ++i) {
    const Buffer& b = buffers_[static_cast<size_t>(i)];
    const Point p{b.line, static_cast<double>(b.arrival_ns - base)};
    while (hull.size() >= 2 && turn(hull[hull.size() - 2], hull.back(), p) <= 0) hull.pop_back();
    hull.push_back(p);
  }
  // A late first buffer starts the hull with a falling segment; lines are exposed forward in time.
  while (hull.size() >= 2 && hull[1].y <= hull[0].y) hull.erase(hull.begin());
  if (hull.size() < 2) return std::nullopt;
  const double y = static_cast<double>(a - base);
  size_t s = 0;  // the segment [s, s + 1] that holds y, or the end segment to extrapolate along
  while (s + 2 < hull.size() && hull[s + 1].y < y) ++s;
  const Point& p = hull[s];
  const Point& q = hull[s + 1];
  const double line = p.x + (y - p.y) * (q.x - p.x) / (q.y - p.y);
  const bool before = y < hull.front().y, after = y > hull.back().y;
  // Extrapolation past the window is refused unless the window is the stream's end there.
  if ((before && (lo > 0 || hull.front().x - line > max_extrapolation_lines)) ||
      (after && (hi < n || line - hull.back().x > max_extrapolation_lines)))
    return std::nullopt;
  return line;
}

}  // namespace lscal::acquire

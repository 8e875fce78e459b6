#include "lscal/acquire/scan_scene_renderer.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <opencv2/imgproc.hpp>

#include "lscal/acquire/capture.h"
#include "lscal/acquire/simulated_conveyor.h"

namespace lscal::acquire {

Expected<std::shared_ptr<ScanSceneRenderer>> ScanSceneRenderer::create(const ScanScene& scene, const ScanRenderOptions& options) {
  auto scan = render_scan(scene, options);
  if (!scan) return scan.error().with_context("simulated conveyor");
  return std::shared_ptr<ScanSceneRenderer>(new ScanSceneRenderer(scene, options, std::move(*scan)));
}

Expected<cv::Mat> ScanSceneRenderer::frame_at_line(double line) const {
  if (scan_.frames.empty()) return Error(ErrorCode::kUnavailable, "simulated conveyor: the scene has no trigger frames");
  const auto nearest = std::min_element(scan_.frames.begin(), scan_.frames.end(), [&](const RenderedTriggerFrame& a, const RenderedTriggerFrame& b) {
    return std::abs(a.line - line) < std::abs(b.line - line);
  });
  // The target plane (z = 0 in target coordinates) seen at both poses: pixel = K [r1 r2 t] (x, y, 1),
  // so the frame at `line` is the one at the trigger line through K [r1 r2 t_line] (K [r1 r2 t_trigger])^-1.
  const Rigid3d frame_from_line = scene_.line_from_frame.inverse();
  const Rigid3d at_trigger = frame_from_line * scene_.geometry.line_from_target_at(nearest->line);
  const Rigid3d at_line = frame_from_line * scene_.geometry.line_from_target_at(line);
  const FrameCamera& cam = scene_.frame_camera;
  Eigen::Matrix3d k;
  k << cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1;
  const auto plane = [&](const Rigid3d& frame_from_target) {
    Eigen::Matrix3d m;
    const Eigen::Matrix3d r = frame_from_target.rotation_matrix();
    m << r.col(0), r.col(1), frame_from_target.translation;
    return Eigen::Matrix3d(k * m);
  };
  const Eigen::Matrix3d h = plane(at_line) * plane(at_trigger).inverse();
  cv::Mat hm(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) hm.at<double>(i, j) = h(i, j);
  cv::Mat out;
  cv::warpPerspective(nearest->image, out, hm, nearest->image.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

cv::Mat ScanSceneRenderer::black_frame() const { return black_; }

Expected<cv::Mat> ScanSceneRenderer::render_line(const Rigid3d&, int lines) {
  auto m = moving_lines(1, lines);
  return std::move(*m);
}

Expected<cv::Mat> ScanSceneRenderer::render_frame(const Rigid3d&) {
  if (scan_.frames.empty()) return Error(ErrorCode::kUnavailable, "simulated conveyor: the scene has no trigger frames");
  return scan_.frames.front().image.clone();
}

std::optional<Expected<cv::Mat>> ScanSceneRenderer::moving_lines(uint64_t sequence, int lines) {
  if (sequence < 1 || lines < 1) return Expected<cv::Mat>(Error(ErrorCode::kInvalidArgument, "simulated conveyor: bad capture"));
  cv::Mat out(lines, scan_.image.cols, scan_.image.type());
  const int64_t first = static_cast<int64_t>(sequence - 1) * lines;
  for (int r = 0; r < lines; ++r) {
    const int row = static_cast<int>(std::min<int64_t>(first + r, scan_.image.rows - 1));
    scan_.image.row(row).copyTo(out.row(r));
  }
  return Expected<cv::Mat>(std::move(out));
}

std::optional<Expected<cv::Mat>> ScanSceneRenderer::moving_frame(uint64_t trigger_sequence) {
  if (trigger_sequence < 1 || trigger_sequence > scan_.frames.size())
    return Expected<cv::Mat>(Error(ErrorCode::kNotFound, "simulated conveyor: no frame for trigger " + std::to_string(trigger_sequence) +
                                                             " (the scene has " + std::to_string(scan_.frames.size()) + ")"));
  return Expected<cv::Mat>(scan_.frames[trigger_sequence - 1].image.clone());
}

Status ConveyorRenderer::begin_scan() {
  std::lock_guard lock(mutex_);
  if (!conveyor_) {
    auto c = ScanSceneRenderer::create(scene_, options_);  // seconds, on the caller's thread
    if (!c) return c.error();
    conveyor_ = std::move(*c);
  }
  if (make_belt_) {
    auto belt = make_belt_();
    if (!belt) return belt.error().with_context("simulated conveyor");
    belt_ = std::move(*belt);
    belt_->start();
  }
  first_line_m_.reset();
  scanning_ = true;
  next_capture_ = next_frame_ = 1;
  line_clock_.clear();
  return Status::ok();
}

void ConveyorRenderer::set_streamed_window_lines(double lines) {
  std::lock_guard lock(mutex_);
  streamed_window_lines_ = lines;
}

void ConveyorRenderer::add_line_clock_locked(int64_t last_line, int64_t exposure_ns) {
  line_clock_.emplace_back(last_line, exposure_ns);
  if (line_clock_.size() > 256) line_clock_.pop_front();
  clock_wake_.notify_all();
}

std::optional<Expected<cv::Mat>> ConveyorRenderer::streamed_frame_at(int64_t exposure_ns) {
  std::shared_ptr<ScanSceneRenderer> c;
  std::optional<double> at;
  double window = 0;
  {
    std::unique_lock lock(mutex_);
    if (!scanning_) return std::nullopt;
    c = conveyor_;
    window = streamed_window_lines_ >= 0 ? streamed_window_lines_ : scene_.trigger_every / 4.0;
    if (line_clock_.empty()) return Expected<cv::Mat>(c->black_frame());  // the line camera has not started
    clock_wake_.wait_for(lock, std::chrono::milliseconds(100),
                         [&] { return !scanning_ || line_clock_.empty() || line_clock_.back().second >= exposure_ns; });
    if (line_clock_.empty()) return Expected<cv::Mat>(c->black_frame());
    // The captures exposed around it; before the oldest or after the newest, at the line rate.
    auto after = std::lower_bound(line_clock_.begin(), line_clock_.end(), exposure_ns,
                                  [](const std::pair<int64_t, int64_t>& k, int64_t t) { return k.second < t; });
    if (after != line_clock_.begin() && after != line_clock_.end() && after->second > std::prev(after)->second) {
      const auto& [l0, t0] = *std::prev(after);
      const auto& [l1, t1] = *after;
      at = static_cast<double>(l0) + static_cast<double>(l1 - l0) * static_cast<double>(exposure_ns - t0) / static_cast<double>(t1 - t0);
    } else {
      const auto& [l, t] = after == line_clock_.end() ? line_clock_.back() : *after;
      at = static_cast<double>(l) + static_cast<double>(exposure_ns - t) * 1e-9 * scene_.clock.line_rate_hz;
    }
  }
  const double line = *at;
  const std::vector<int> triggers = scene_.trigger_lines();
  const bool near = std::any_of(triggers.begin(), triggers.end(), [&](int t) { return std::abs(line - t) <= window; });
  if (!near) return Expected<cv::Mat>(c->black_frame());
  return c->frame_at_line(line);
}

void ConveyorRenderer::end_scan() {
  std::shared_ptr<SimulatedConveyor> belt;
  {
    std::lock_guard lock(mutex_);
    scanning_ = false;
    belt = belt_;
  }
  clock_wake_.notify_all();
  if (belt) belt->stop();  // joins the encoder's thread: outside the lock
}

std::shared_ptr<const SimulatedConveyor> ConveyorRenderer::belt() const {
  std::lock_guard lock(mutex_);
  return belt_;
}

std::optional<Expected<cv::Mat>> ConveyorRenderer::lines_at(const std::vector<int64_t>& exposure_ns) {
  std::shared_ptr<ScanSceneRenderer> c;
  std::shared_ptr<SimulatedConveyor> belt;
  double origin = 0;
  {
    std::lock_guard lock(mutex_);
    if (!scanning_ || exposure_ns.empty()) return std::nullopt;
    if (!belt_) {
      // A constant-speed conveyor, the capture's lines timed by the camera: its last line's
      // exposure is the belt's clock for a streaming frame camera (streamed_frame_at).
      const uint64_t k = next_capture_++;
      const int lines = static_cast<int>(exposure_ns.size());
      add_line_clock_locked(static_cast<int64_t>(k) * lines - 1, exposure_ns.back());
      return conveyor_->moving_lines(k, lines);
    }
    c = conveyor_;
    belt = belt_;
    if (!first_line_m_) first_line_m_ = belt->position_m(exposure_ns.front());
    origin = *first_line_m_;
  }
  const cv::Mat& image = c->scan().image;
  const double metres_per_row = scene_.geometry.velocity.norm();
  cv::Mat out(static_cast<int>(exposure_ns.size()), image.cols, image.type());
  for (size_t i = 0; i < exposure_ns.size(); ++i) {
    const double row = std::round((belt->position_m(exposure_ns[i]) - origin) / metres_per_row);
    image.row(static_cast<int>(std::clamp(row, 0.0, static_cast<double>(image.rows - 1)))).copyTo(out.row(static_cast<int>(i)));
  }
  return Expected<cv::Mat>(std::move(out));
}

bool ConveyorRenderer::scanning() const {
  std::lock_guard lock(mutex_);
  return scanning_;
}

std::shared_ptr<const ScanSceneRenderer> ConveyorRenderer::rendered() const {
  std::lock_guard lock(mutex_);
  return conveyor_;
}

Expected<cv::Mat> ConveyorRenderer::render_line(const Rigid3d& frame_from_pattern, int lines) {
  return still_->render_line(frame_from_pattern, lines);
}

Expected<cv::Mat> ConveyorRenderer::render_frame(const Rigid3d& frame_from_pattern) { return still_->render_frame(frame_from_pattern); }

std::optional<Expected<cv::Mat>> ConveyorRenderer::moving_lines(uint64_t /*sequence*/, int lines) {
  std::shared_ptr<ScanSceneRenderer> c;
  uint64_t k = 0;
  {
    std::lock_guard lock(mutex_);
    if (!scanning_) return std::nullopt;
    c = conveyor_;
    k = next_capture_++;
    // The belt's clock for a streaming frame camera: this capture's last line is exposed now (as a
    // camera delivers a buffer when its last line is read out).
    add_line_clock_locked(static_cast<int64_t>(k) * lines - 1, monotonic_now_ns());
  }
  return c->moving_lines(k, lines);
}

std::optional<Expected<cv::Mat>> ConveyorRenderer::moving_frame(uint64_t /*trigger_sequence*/) {
  std::shared_ptr<ScanSceneRenderer> c;
  uint64_t k = 0;
  {
    std::lock_guard lock(mutex_);
    if (!scanning_) return std::nullopt;
    c = conveyor_;
    k = next_frame_++;
  }
  return c->moving_frame(k);
}

}  // namespace lscal::acquire

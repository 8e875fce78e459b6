#include "lscal/acquire/scan_scene_renderer.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "lscal/acquire/simulated_conveyor.h"

namespace lscal::acquire {

Expected<std::shared_ptr<ScanSceneRenderer>> ScanSceneRenderer::create(const ScanScene& scene, const ScanRenderOptions& options) {
  auto scan = render_scan(scene, options);
  if (!scan) return scan.error().with_context("simulated conveyor");
  return std::shared_ptr<ScanSceneRenderer>(new ScanSceneRenderer(scene, std::move(*scan)));
}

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
  return Status::ok();
}

void ConveyorRenderer::end_scan() {
  std::shared_ptr<SimulatedConveyor> belt;
  {
    std::lock_guard lock(mutex_);
    scanning_ = false;
    belt = belt_;
  }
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
    if (!scanning_ || !belt_ || exposure_ns.empty()) return std::nullopt;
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

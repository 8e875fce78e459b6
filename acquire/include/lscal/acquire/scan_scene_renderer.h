// The simulated rig's moving target (a conveyor): a scan rendered by the calibration core's scan
// renderer (lscal/calib/simulate/render_scan.h, issue 13) once, served to the simulated line
// camera capture by capture and to the simulated frame camera trigger by trigger
// (SceneRenderer::moving_lines / moving_frame). Lines past the rendered scan are the last line
// (the belt runs on, empty of new target).
#pragma once

#include <functional>
#include <mutex>
#include <optional>
#include <vector>

#include "lscal/acquire/scene_renderer.h"
#include "lscal/calib/simulate/render_scan.h"

namespace lscal::acquire {

class ScanSceneRenderer final : public SceneRenderer {
 public:
  // Renders the whole scan now (errors: the scene's or the renderer's).
  static Expected<std::shared_ptr<ScanSceneRenderer>> create(const ScanScene& scene, const ScanRenderOptions& options);

  Expected<cv::Mat> render_line(const Rigid3d& frame_from_pattern, int lines) override;
  Expected<cv::Mat> render_frame(const Rigid3d& frame_from_pattern) override;
  std::optional<Expected<cv::Mat>> moving_lines(uint64_t sequence, int lines) override;
  std::optional<Expected<cv::Mat>> moving_frame(uint64_t trigger_sequence) override;

  const ScanScene& scene() const { return scene_; }
  const RenderedScan& scan() const { return scan_; }

 private:
  ScanSceneRenderer(ScanScene scene, RenderedScan scan) : scene_(std::move(scene)), scan_(std::move(scan)) {}
  const ScanScene scene_;
  const RenderedScan scan_;
};

// The simulated rig with a conveyor (lscald's scan mode): the still scene of `still` (the
// calibration poses the operator holds) except while a scan runs. begin_scan() renders the
// conveyor's scene (on first use; every scan sees the same scene) and from then on the line
// camera's captures are the scan's consecutive lines in the order the cameras ask for them (the
// belt moves on whether or not the host receives a buffer, so a lost buffer is a gap in the
// recorded scan, as on a rig), and the k-th frame asked for is the scene's k-th trigger frame;
// end_scan() returns to the still scene. Thread-safe (the cameras render on their own threads).
//
// With a belt (simulated_conveyor.h: a speed that varies, an encoder on an in-memory line), each
// begin_scan() makes a new belt and starts it, end_scan() stops it, and the line camera's lines are
// the rows the belt shows at their exposure times (lines_at), counted from the first line exposed
// in the scan (row 0; rows |V| of the scene apart): a camera line-triggered by the belt's encoder
// (LineStart, one line per encoder_divider pulses of |V| / encoder_divider each) records the
// scene's rows one for one whatever the speed, and the k-th frame is still the scene's k-th.
class SimulatedConveyor;
class ConveyorRenderer final : public SceneRenderer {
 public:
  using BeltFactory = std::function<Expected<std::shared_ptr<SimulatedConveyor>>()>;
  ConveyorRenderer(std::shared_ptr<SceneRenderer> still, ScanScene scene, ScanRenderOptions options, BeltFactory belt = {})
      : still_(std::move(still)), scene_(std::move(scene)), options_(std::move(options)), make_belt_(std::move(belt)) {}

  Status begin_scan();  // errors: the scene's, the renderer's or the belt's
  void end_scan();
  bool scanning() const;
  const ScanScene& scene() const { return scene_; }
  // The rendered scan (nullptr before the first begin_scan()).
  std::shared_ptr<const ScanSceneRenderer> rendered() const;
  // The belt of the current or last scan (nullptr: none).
  std::shared_ptr<const SimulatedConveyor> belt() const;

  Expected<cv::Mat> render_line(const Rigid3d& frame_from_pattern, int lines) override;
  Expected<cv::Mat> render_frame(const Rigid3d& frame_from_pattern) override;
  std::optional<Expected<cv::Mat>> moving_lines(uint64_t sequence, int lines) override;
  std::optional<Expected<cv::Mat>> moving_frame(uint64_t trigger_sequence) override;
  std::optional<Expected<cv::Mat>> lines_at(const std::vector<int64_t>& exposure_ns) override;

 private:
  const std::shared_ptr<SceneRenderer> still_;
  const ScanScene scene_;
  const ScanRenderOptions options_;
  const BeltFactory make_belt_;
  mutable std::mutex mutex_;
  std::shared_ptr<ScanSceneRenderer> conveyor_;
  std::shared_ptr<SimulatedConveyor> belt_;
  std::optional<double> first_line_m_;  // the belt's travel at the scan's first line
  bool scanning_ = false;
  uint64_t next_capture_ = 1, next_frame_ = 1;
};

}  // namespace lscal::acquire

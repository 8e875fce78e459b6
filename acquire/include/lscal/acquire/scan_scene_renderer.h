// The simulated rig's moving target (a conveyor): a scan rendered by the calibration core's scan
// renderer (lscal/calib/simulate/render_scan.h, issue 13) once, served to the simulated line
// camera capture by capture and to the simulated frame camera trigger by trigger
// (SceneRenderer::moving_lines / moving_frame). Lines past the rendered scan are the last line
// (the belt runs on, empty of new target).
#pragma once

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

}  // namespace lscal::acquire

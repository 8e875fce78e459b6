#include "lscal/acquire/calib_scene_renderer.h"

namespace lscal::acquire {

Expected<cv::Mat> CalibSceneRenderer::render_line(const Rigid3d& frame_from_pattern, int lines) {
  RenderOptions o = options_;
  o.seed = options_.seed + line_renders_++;
  auto r = render_line_capture(rig_.line_camera, rig_.pattern, frame_from_pattern, lines, o);
  if (!r) return r.error().with_context("simulated line camera");
  return std::move(r->image);
}

Expected<cv::Mat> CalibSceneRenderer::render_frame(const Rigid3d& frame_from_pattern) {
  RenderOptions o = options_;
  o.seed = options_.seed + frame_renders_++;
  auto r = lscal::render_frame(rig_.frame_camera, rig_.pattern, frame_from_pattern, o);
  if (!r) return r.error().with_context("simulated frame camera");
  return std::move(r->image);
}

}  // namespace lscal::acquire

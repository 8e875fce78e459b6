#include "lscal/calib/simulate/render_scan.h"

#include <cmath>
#include <limits>
#include <string>

#include "core/strprintf.h"
#include "lscal/calib/simulate/simulation.h"
#include "simulate/render_internal.h"

namespace lscal {

using detail::strprintf;

Status ScanScene::check() const {
  if (Status s = geometry.check(); !s) return s.error().with_context("scan geometry");
  if (geometry.intrinsics.sensor_pixels < 2 || geometry.intrinsics.sensor_pixels > 16384)
    return Error(ErrorCode::kInvalidArgument, "scan geometry: intrinsics.sensor_pixels (the scan's width) must be in [2, 16384]");
  if (lines < 2 || lines > 65536) return Error(ErrorCode::kInvalidArgument, "scan: lines must be in [2, 65536]");
  if (trigger_every < 0) return Error(ErrorCode::kInvalidArgument, "scan: trigger_every must be >= 0 (0: no frames)");
  if (trigger_every > 0) {
    if (first_trigger < 0 || first_trigger >= lines)
      return Error(ErrorCode::kInvalidArgument, "scan: first_trigger must be a line of the scan (0.." + std::to_string(lines - 1) + ")");
    if (Status s = frame_camera.check(); !s) return s.error().with_context("frame camera");
  }
  if (target == ScanTargetKind::kChessboard) {
    if (Status s = board.check(); !s) return s.error().with_context("chessboard");
  } else if (Status s = pattern.check(); !s) {
    return s.error().with_context("pattern");
  }
  return Status::ok();
}

std::vector<int> ScanScene::trigger_lines() const {
  std::vector<int> out;
  if (trigger_every <= 0) return out;
  for (int l = first_trigger; l < lines; l += trigger_every) out.push_back(l);
  return out;
}

Status ScanRenderOptions::check() const {
  if (Status s = image.check(); !s) return s;
  if (!(along_track_blur_lines <= 50))
    return Error(ErrorCode::kInvalidArgument, "scan render options: along_track_blur_lines must be <= 50 (< 0: the optical blur)");
  return Status::ok();
}

Expected<RenderedScan> render_scan(const ScanScene& scene, const ScanRenderOptions& options) {
  if (Status s = options.check(); !s) return s.error();
  if (Status s = scene.check(); !s) return s.error();
  const ScanGeometry& g = scene.geometry;
  const LineScanIntrinsics& in = g.intrinsics;
  const int W = in.sensor_pixels, H = scene.lines;
  const RenderOptions& o = options.image;

  // The normalised coordinate s of every column boundary v = i - 0.5: the intrinsics do not change
  // along the scan, so each is unprojected once.
  std::vector<double> s_of(static_cast<size_t>(W + 1), std::numeric_limits<double>::quiet_NaN());
  for (int i = 0; i <= W; ++i)
    if (auto s = in.unproject(i - 0.5)) s_of[static_cast<size_t>(i)] = *s;

  // Target coordinates of every scan-pixel corner (u = j - 0.5, v = i - 0.5): at line u the target is
  // at line_from_target_at(u); the ray (0, s, 1) meets its plane n . (x - t(u)) = 0.
  const Eigen::Matrix3d R = g.line_from_target.rotation_matrix();
  const Eigen::Vector3d n = R.col(2);
  cv::Mat corners(H + 1, W + 1, CV_64FC2);
  for (int j = 0; j <= H; ++j) {
    const Eigen::Vector3d t = g.line_from_target.translation + (j - 0.5) * g.velocity;
    const double nt = n.dot(t);
    for (int i = 0; i <= W; ++i) {
      cv::Vec2d& out = corners.at<cv::Vec2d>(j, i);
      const double s = s_of[static_cast<size_t>(i)];
      const Eigen::Vector3d d(0.0, s, 1.0);
      const double nd = n.dot(d);
      const double lambda = nd != 0 ? nt / nd : -1.0;
      if (!std::isfinite(s) || !(lambda > 0)) {
        out = cv::Vec2d(std::nan(""), std::nan(""));
        continue;
      }
      const Eigen::Vector3d P = R.transpose() * (lambda * d - t);
      out = cv::Vec2d(P.x(), P.y());
    }
  }
  const double blur_rows = options.along_track_blur_lines < 0 ? o.blur_sigma_px : options.along_track_blur_lines;

  RenderedScan out;
  if (scene.target == ScanTargetKind::kChessboard) {
    const ChessboardTarget& b = scene.board;
    out.image = internal::image_from_footprints(
        corners, o, [&b](double X, double Y) { return internal::board_shade(b, X, Y); }, internal::board_target(b),
        blur_rows, internal::Vignetting::kAlongColumns);
    const auto pts = b.object_points();
    for (size_t k = 0; k < pts.size(); ++k) {
      const Eigen::Vector2d xy = pts[k].head<2>();
      auto uv = project_to_scan(g, xy);
      // Only corners inside the scan (rows and columns) are truth a detector can find.
      if (!uv || uv->x() < -0.5 || uv->x() > H - 0.5) continue;
      out.corners.push_back({static_cast<int>(k), xy, *uv});
    }
  } else {
    const Pattern& p = scene.pattern;
    out.image = internal::image_from_footprints(
        corners, o, [&p](double X, double Y) { return internal::pattern_shade(p, X, Y); }, internal::pattern_target(p),
        blur_rows, internal::Vignetting::kAlongColumns);
    for (int row = 0; row < H; ++row) {
      auto edges = internal::line_edge_truth(in, p, g.line_from_target_at(row));
      if (!edges) continue;  // this row's cut misses a feature line: no edges to measure in it
      for (const EdgeObservation& e : *edges) out.edges.push_back({row, e.line, e.v});
    }
  }

  if (options.frames) {
    const Rigid3d frame_from_line = scene.line_from_frame.inverse();
    for (int line : scene.trigger_lines()) {
      RenderedTriggerFrame f;
      f.line = line;
      f.frame_from_target = frame_from_line * g.line_from_target_at(line);
      RenderOptions fo = o;
      fo.seed = o.seed * 7919 + static_cast<uint64_t>(line) + 1;  // each frame its own noise
      auto img = scene.target == ScanTargetKind::kChessboard ? render_chessboard(scene.frame_camera, scene.board, f.frame_from_target, fo)
                                                             : render_frame(scene.frame_camera, scene.pattern, f.frame_from_target, fo);
      if (!img) return img.error().with_context(strprintf("frame at trigger line %d", line));
      f.image = std::move(img->image);
      f.truth = std::move(img->truth);
      out.frames.push_back(std::move(f));
    }
  }
  return out;
}

namespace {

// The target's pose at line 0 such that at line `mid` its centre `centre` (target coordinates) is on
// the view plane at (0, y, z), tilted by rx about the line X axis and ry about Y; `axes` maps the
// target axes to the line frame before the tilt.
Rigid3d pose_at_line0(const Eigen::Matrix3d& axes, double rx, double ry, const Eigen::Vector3d& centre, double y, double z,
                      const Eigen::Vector3d& velocity, double mid) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY())).toRotationMatrix() * axes;
  const Eigen::Vector3d t_mid = Eigen::Vector3d(0, y, z) - R * centre;
  return Rigid3d(R, t_mid - mid * velocity);
}

// Target axes in the line frame: the chessboard's X across the track (line Y), its Y along the motion
// (line -X), the printed side towards the camera (its Z away from it, as in paper_pose), so that with
// V_x > 0 the scan shows the board as a frame camera in front of it would (X along v, Y along u).
Eigen::Matrix3d board_axes() {
  Eigen::Matrix3d A;
  A.col(0) = Eigen::Vector3d(0, 1, 0);
  A.col(1) = Eigen::Vector3d(-1, 0, 0);
  A.col(2) = Eigen::Vector3d(0, 0, 1);
  return A;
}
// The pattern's X (along its triangles) along the motion, its Y (across the stack) across the track.
Eigen::Matrix3d pattern_axes() { return Eigen::Matrix3d::Identity(); }

Pattern scaled_pattern(Pattern p, double k) {
  p.name += "-scaled";
  p.triangle_width *= k, p.triangle_height *= k, p.marker_size *= k;
  p.sheet_width *= k, p.sheet_height *= k, p.sheet_origin *= k;
  for (auto& m : p.markers) m.centre *= k;
  return p;
}

ScanScene scene_with_target(ScanScene s, ScanTargetKind kind, double y, double z) {
  s.target = kind;
  const double mid = 0.5 * (s.lines - 1);
  if (kind == ScanTargetKind::kChessboard) {
    const ChessboardTarget& b = s.board;
    const Eigen::Vector3d c(0.5 * (b.inner_cols - 1) * b.square, 0.5 * (b.inner_rows - 1) * b.square, 0);
    s.geometry.line_from_target = pose_at_line0(board_axes(), 20 * M_PI / 180, 10 * M_PI / 180, c, y, z, s.geometry.velocity, mid);
  } else {
    const Pattern& p = s.pattern;
    const Eigen::Vector3d c(0.5 * p.triangle_width, 0.5 * p.height(), 0);
    s.geometry.line_from_target = pose_at_line0(pattern_axes(), 20 * M_PI / 180, 10 * M_PI / 180, c, y, z, s.geometry.velocity, mid);
  }
  return s;
}

}  // namespace

ScanScene paper_scan_scene(ScanTargetKind kind, int lines, double metres_per_line, int triggers) {
  return paper_scan_scene(kind, lines, metres_per_line * Eigen::Vector3d(0.995, 0.05, 0.087).normalized(), triggers);
}

ScanScene paper_scan_scene(ScanTargetKind kind, int lines, const Eigen::Vector3d& velocity_m_per_line, int triggers) {
  const SimulatedRig paper = paper_rig();
  ScanScene s;
  s.geometry.intrinsics = paper.line_camera.intrinsics;
  s.geometry.velocity = velocity_m_per_line;
  s.lines = lines;
  s.clock.kind = LineClock::Kind::kTime;
  s.clock.line_rate_hz = 10000;
  s.frame_camera = paper.frame_camera;
  s.line_from_frame = paper.line_camera.line_from_frame;
  s.trigger_every = triggers > 0 ? std::max(1, lines / triggers) : 0;
  s.first_trigger = s.trigger_every / 2;
  s.board = ChessboardTarget{9, 6, 0.02};
  s.pattern = Pattern::paper_real();
  return scene_with_target(s, kind, -0.05, 1.0);
}

ScanScene small_scan_scene(ScanTargetKind kind, int lines) {
  ScanScene s;
  s.geometry.intrinsics.f = 2000;
  s.geometry.intrinsics.v0 = 400;
  s.geometry.intrinsics.distortion = LineDistortion::kPaperK;
  s.geometry.intrinsics.k = {0.0, 0.001, 0.0, 0.0};
  s.geometry.intrinsics.sensor_pixels = 800;
  s.geometry.velocity = 2e-4 * Eigen::Vector3d(0.995, 0.05, 0.087).normalized();
  s.lines = lines;
  s.clock.kind = LineClock::Kind::kTime;
  s.clock.line_rate_hz = 5000;
  s.frame_camera = FrameCamera::pinhole(800, 600, 1500, 1500, 400, 300);
  s.line_from_frame = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, -0.02, 0));
  s.trigger_every = std::max(1, lines / 6);
  s.first_trigger = s.trigger_every / 2;
  s.board = ChessboardTarget{9, 6, 0.01};
  s.pattern = scaled_pattern(Pattern::paper_real(), 0.4);
  return scene_with_target(s, kind, 0.0, 0.5);
}

}  // namespace lscal

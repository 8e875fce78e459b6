#include "lscal/calib/simulate/scan_experiment.h"

#include <cmath>
#include <cstdio>

#include "lscal/calib/measure/frame_calibration.h"
#include "lscal/calib/measure/scan_measurement.h"
#include "lscal/calib/motion/motion_outputs.h"
#include "lscal/calib/motion/rectification.h"
#include "lscal/calib/session/scan_measurement_io.h"

namespace lscal {

namespace {

double along_track(const MotionCalibration& m, double* sigma) {
  MotionOutputsOptions o;
  o.clock.line_rate_hz = 1;
  auto out = motion_outputs(m, o);
  if (!out) return std::nan("");
  if (sigma) *sigma = out->along_track_mm_per_line.sigma;
  return out->along_track_mm_per_line.value;
}

}  // namespace

Expected<ScanTrial> run_scan_trial(const ScanScene& scene, uint64_t seed, const ScanTrialOptions& options) {
  ScanRenderOptions ro = options.render;
  ro.image.seed = seed;
  auto scan = render_scan(scene, ro);
  if (!scan) return scan.error();
  CalibrationState rig;
  rig.camera.intrinsics = scene.geometry.intrinsics;
  rig.camera.line_from_frame = scene.line_from_frame;
  rig.frame_camera = scene.frame_camera;
  std::vector<std::pair<double, cv::Mat>> frames;
  for (const auto& f : scan->frames) frames.emplace_back(f.line, f.image);
  const bool pattern = scene.target == ScanTargetKind::kPattern;
  auto measured = pattern ? measure_pattern_scan(scan->image, frames, scene.pattern, rig, options.motion, {})
                          : measure_chessboard_scan(scan->image, frames, scene.board, rig, options.motion, {});
  if (!measured) return measured.error();
  const ScanObservations& obs = measured->observations;

  ScanTrial t;
  t.truth = scene.geometry;
  auto estimates = calibrate_motion(rig, obs, options.motion, options.estimate_noise);
  if (!estimates) return estimates.error();
  if (!estimates->frames_only) return Error(ErrorCode::kDegenerate, "frames-only: the scan has fewer than 2 trigger frames");
  const MotionOptions& mo = estimates->options;
  t.frames_only = *estimates->frames_only;
  t.joint = estimates->joint;
  auto crlb = motion_crlb(rig, scene.geometry, obs, mo);
  if (crlb) t.crlb = *crlb;
  MotionCalibration truth;
  truth.geometry = scene.geometry;
  t.along_truth = along_track(truth, nullptr);
  t.along_joint = along_track(t.joint, &t.along_joint_sigma);
  t.along_frames = along_track(t.frames_only, &t.along_frames_sigma);
  if (!options.rectify || pattern) return t;  // the rectified corners: chessboard scans only

  // The board's region with a border of 1.5 squares.
  const ChessboardTarget& b = scene.board;
  MetricGrid grid;
  grid.pixel_m = options.rectify_pixel_m;
  grid.origin = Eigen::Vector2d(-1.5 * b.square, -1.5 * b.square);
  grid.width = static_cast<int>(std::round((b.inner_cols + 2) * b.square / grid.pixel_m));
  grid.height = static_cast<int>(std::round((b.inner_rows + 2) * b.square / grid.pixel_m));
  ScanGeometry est = t.joint.geometry;
  est.intrinsics.sensor_pixels = scene.geometry.intrinsics.sensor_pixels;
  auto map = build_rectification_map(est, grid);
  if (!map) return map.error();
  auto sigma = position_sigma_map(est, grid, t.joint.covariance, scene.lines);
  if (!sigma) return sigma.error();
  const cv::Mat metric = rectify_scan(scan->image, *map);
  auto found = detect_chessboard(metric, b);
  if (!found) return found.error().with_context("rectified scan");
  const auto pts = b.object_points();
  std::vector<Eigen::Vector2d> expected_px;
  for (const auto& p : pts) expected_px.push_back((p.head<2>() - grid.origin) / grid.pixel_m);
  const auto refined = refine_corners(metric, *found, std::clamp(static_cast<int>(0.3 * b.square / grid.pixel_m), 5, 30));
  const auto labelled = relabel_grid(refined, b, match_grid(refined, b, expected_px, 2).labelling);
  for (const ScanCornerTruth& c : scan->corners) {
    auto xy = scan_to_target(est, c.scan);  // where the estimated map puts the true corner
    if (!xy) continue;
    const Eigen::Vector2d px = (c.target - grid.origin) / grid.pixel_m;
    const int col = static_cast<int>(std::round(px.x())), row = static_cast<int>(std::round(px.y()));
    if (col < 0 || row < 0 || col >= grid.width || row >= grid.height) continue;
    t.map_error_mm.push_back(1e3 * (*xy - c.target).norm());
    t.map_sigma_mm.push_back(sigma->at<float>(row, col));
    t.rectified_error_mm.push_back(
        1e3 * (grid.target_of(labelled[static_cast<size_t>(c.id)].x(), labelled[static_cast<size_t>(c.id)].y()) - c.target).norm());
  }
  return t;
}

Expected<ScanExperimentSummary> run_scan_experiment(const ScanScene& scene, int runs, uint64_t seed, const ScanTrialOptions& options) {
  if (runs < 1) return Error(ErrorCode::kInvalidArgument, "scan experiment: runs must be >= 1");
  ScanExperimentSummary r;
  r.runs = runs;
  double vz2_joint = 0, vz2_frames = 0, az2_joint = 0, az2_frames = 0, map_z2 = 0, rect2 = 0;
  for (int k = 0; k < runs; ++k) {
    auto t = run_scan_trial(scene, seed + static_cast<uint64_t>(k), options);
    if (!t || !t->joint.success) {
      r.failures.push_back("run " + std::to_string(k) + ": " + (t ? t->joint.message : t.error().message));
      continue;
    }
    ++r.succeeded;
    for (int i = 0; i < 3; ++i) {
      const double ej = t->joint.geometry.velocity[i] - scene.geometry.velocity[i];
      const double ef = t->frames_only.geometry.velocity[i] - scene.geometry.velocity[i];
      r.mae_joint[i] += std::abs(ej), r.mae_frames[i] += std::abs(ef);
      if (t->crlb.rows() > i) r.crlb_mae[i] += std::sqrt(2 / M_PI) * std::sqrt(t->crlb(i, i));
      vz2_joint += ej * ej / t->joint.covariance(i, i);
      vz2_frames += ef * ef / t->frames_only.covariance(i, i);
    }
    az2_joint += std::pow((t->along_joint - t->along_truth) / t->along_joint_sigma, 2);
    r.along_max_z_joint = std::max(r.along_max_z_joint, std::abs(t->along_joint - t->along_truth) / t->along_joint_sigma);
    az2_frames += std::pow((t->along_frames - t->along_truth) / t->along_frames_sigma, 2);
    r.along_max_rel_joint = std::max(r.along_max_rel_joint, std::abs(t->along_joint / t->along_truth - 1));
    r.along_mae_rel_joint += std::abs(t->along_joint / t->along_truth - 1);
    for (size_t i = 0; i < t->map_error_mm.size(); ++i) {
      map_z2 += std::pow(t->map_error_mm[i] / t->map_sigma_mm[i], 2);
      rect2 += std::pow(t->rectified_error_mm[i], 2);
      ++r.corners;
    }
  }
  if (r.succeeded == 0) return Error(ErrorCode::kNotConverged, "scan experiment: every run failed (" + r.failures.front() + ")");
  const double n = r.succeeded;
  for (int i = 0; i < 3; ++i) r.mae_joint[i] /= n, r.mae_frames[i] /= n, r.crlb_mae[i] /= n;
  r.along_mae_rel_joint /= n;
  r.v_z_rms_joint = std::sqrt(vz2_joint / (3 * n));
  r.v_z_rms_frames = std::sqrt(vz2_frames / (3 * n));
  r.along_z_rms_joint = std::sqrt(az2_joint / n);
  r.along_z_rms_frames = std::sqrt(az2_frames / n);
  if (r.corners > 0) {
    r.rectified_rms_mm = std::sqrt(rect2 / r.corners);
    r.sigma_map_z_rms = std::sqrt(map_z2 / r.corners);
  }
  return r;
}

std::string to_text(const ScanExperimentSummary& s) {
  char buf[512];
  std::string out;
  std::snprintf(buf, sizeof buf, "%d/%d runs\n", s.succeeded, s.runs);
  out += buf;
  const char* axis[3] = {"V_x", "V_y", "V_z"};
  for (int i = 0; i < 3; ++i) {
    std::snprintf(buf, sizeof buf, "  %s: MAE joint %.3e, frames-only %.3e, CRLB-implied %.3e m/line: joint/CRLB %.3f\n", axis[i],
                  s.mae_joint[i], s.mae_frames[i], s.crlb_mae[i], s.mae_joint[i] / s.crlb_mae[i]);
    out += buf;
  }
  std::snprintf(buf, sizeof buf, "  V z RMS (per component): joint %.3f, frames-only %.3f\n", s.v_z_rms_joint, s.v_z_rms_frames);
  out += buf;
  std::snprintf(buf, sizeof buf,
                "  along-track pixel size: |relative error| joint mean %.2e, max %.2e (max |z| %.2f); z RMS joint %.3f, frames-only %.3f\n",
                s.along_mae_rel_joint, s.along_max_rel_joint, s.along_max_z_joint, s.along_z_rms_joint, s.along_z_rms_frames);
  out += buf;
  if (s.corners == 0) return out + [&] {
    std::string f;
    for (const auto& x : s.failures) f += "  failed: " + x + "\n";
    return f;
  }();
  std::snprintf(buf, sizeof buf, "  rectified at 0.1 mm/px: corner RMS %.5f mm; sigma-map z RMS %.3f (%d corners)\n", s.rectified_rms_mm,
                s.sigma_map_z_rms, s.corners);
  out += buf;
  for (const auto& f : s.failures) out += "  failed: " + f + "\n";
  return out;
}

}  // namespace lscal

// lscal's triangle pattern in a scan (issue 13): the 2n edges of every scan row (each row a cut, as
// in the static method) and the markers of the trigger frames, measured by the static detectors
// (measure_pattern_scan, session/scan_measurement_io.h), then the joint motion estimate with its
// covariance beside the Cramér–Rao bound. Two renders of small_scan_scene(kPattern) (600 x 800,
// 6 trigger frames), noise-free and noisy, shared by the file.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "lscal/calib/motion/motion_calibration.h"
#include "lscal/calib/motion/motion_outputs.h"
#include "lscal/calib/session/scan_measurement_io.h"
#include "lscal/calib/simulate/render_scan.h"
#include "scan_fixture.h"

namespace lscal {
namespace {

const ScanScene& scene() {
  static const ScanScene s = small_scan_scene(ScanTargetKind::kPattern);
  return s;
}

const RenderedScan& rendered(bool noisy) {
  auto render = [](bool with_noise) {
    ScanRenderOptions o = testing::exact_scan_options();
    if (with_noise) {
      o.image.read_noise_dn = 2;
      o.image.shot_noise = true;
      o.image.seed = 7;
    }
    auto r = render_scan(scene(), o);
    EXPECT_TRUE(r.has_value()) << r.error().message;
    return r ? std::move(*r) : RenderedScan{};
  };
  if (noisy) {
    static const RenderedScan noisy_scan = render(true);
    return noisy_scan;
  }
  static const RenderedScan exact = render(false);  // each rendered only by the tests that use it (ctest: a process per test)
  return exact;
}

CalibrationState rig() {
  CalibrationState r;
  r.camera.intrinsics = scene().geometry.intrinsics;
  r.camera.line_from_frame = scene().line_from_frame;
  r.frame_camera = scene().frame_camera;
  return r;
}

std::vector<std::pair<double, cv::Mat>> frames_of(const RenderedScan& scan) {
  std::vector<std::pair<double, cv::Mat>> frames;
  for (const RenderedTriggerFrame& f : scan.frames) frames.emplace_back(f.line, f.image);
  return frames;
}

Expected<MeasuredScan> measure(const RenderedScan& scan) {
  return measure_pattern_scan(scan.image, frames_of(scan), scene().pattern, rig(), MotionOptions{}, {});
}

double relative_v_error(const ScanGeometry& g) { return (g.velocity - scene().geometry.velocity).norm() / scene().geometry.velocity.norm(); }

// The render's exact edges (row, feature line, v) and markers as observations: the edge residual's
// model (ScanEdgeResidual: row i cuts feature line L_j at the target's pose of line i) is the
// renderer's, so the joint estimate from them is the truth.
TEST(PatternScan, ExactEdgesAndMarkersGiveTheTruth) {
  const RenderedScan& scan = rendered(false);
  ASSERT_GT(scan.edges.size(), 1000u);
  ScanObservations obs;
  for (const ScanEdgeTruth& e : scan.edges) obs.edge_points.push_back({static_cast<double>(e.row), e.v, scene().pattern.feature_line(e.line)});
  for (const RenderedTriggerFrame& f : scan.frames) {
    TriggerFrame t;
    t.line = f.line;
    for (const MarkerObservation& m : f.truth) t.points.push_back({scene().pattern.find_marker(m.id)->centre, m.pixel});
    obs.frames.push_back(std::move(t));
  }
  MotionOptions o;
  o.use_scan_points = false;
  auto joint = calibrate_motion_joint(rig(), obs, o);
  ASSERT_TRUE(joint.has_value()) << joint.error().message;
  EXPECT_LT(relative_v_error(joint->geometry), 1e-6);
  EXPECT_LT((joint->geometry.line_from_target.translation - scene().geometry.line_from_target.translation).norm(), 1e-6 * 0.5);
  EXPECT_LT(joint->residuals.edge_rms, 1e-6);
}

// The detectors on the noise-free render: every accepted row's edges against the render's truth,
// and V from them. The static line measurement's own error limits it, not the estimator (the exact
// edges above give 1e-6): measured, its edges are 0.0083 px RMS off the truth, L1's by a mean
// 0.0083 px (a pixel-phase bias: the base lines stay near one phase along the scan); V_x within
// 3.3e-5 relative, |V| within 2.4e-4 (V_z, along the optical axis, the least determined).
TEST(PatternScan, MeasuredNoiseFreeScanGivesTheTruth) {
  const RenderedScan& scan = rendered(false);
  auto m = measure(scan);
  ASSERT_TRUE(m.has_value()) << m.error().message;
  EXPECT_EQ(m->observations.frames.size(), scan.frames.size());
  EXPECT_GT(m->edge_rows, 300);
  EXPECT_LT(m->edge_prediction_rms_px, 1.0);
  // Each measured edge against the truth of its row and feature line.
  double ss = 0;
  int n = 0;
  for (const ScanEdgePoint& e : m->observations.edge_points)
    for (const ScanEdgeTruth& t : scan.edges)
      if (t.row == static_cast<int>(e.line) && scene().pattern.feature_line(t.line).isApprox(e.target_line)) {
        ss += (e.v - t.v) * (e.v - t.v), ++n;
        break;
      }
  ASSERT_EQ(n, static_cast<int>(m->observations.edge_points.size()));
  const double rms = std::sqrt(ss / n);
  auto est = calibrate_motion(rig(), m->observations, MotionOptions{}, true);
  ASSERT_TRUE(est.has_value()) << est.error().message;
  std::printf("noise-free pattern scan: %d rows, %d edges, %.5f px RMS vs truth; V relative error %.2e (joint)\n", m->edge_rows, n, rms,
              relative_v_error(est->joint.geometry));
  EXPECT_LT(rms, 0.012);
  EXPECT_LT(std::abs(est->joint.geometry.velocity.x() / scene().geometry.velocity.x() - 1), 1e-4);
  EXPECT_LT(relative_v_error(est->joint.geometry), 5e-4);
}

// The noisy render: the joint V and along-track pixel size within 4 of their stated sigma (the
// noise estimated from the residuals), and the covariance at the CRLB of the same design.
TEST(PatternScan, NoisyScanIsWithinItsSigmaAndAtTheBound) {
  auto m = measure(rendered(true));
  ASSERT_TRUE(m.has_value()) << m.error().message;
  auto est = calibrate_motion(rig(), m->observations, MotionOptions{}, true);
  ASSERT_TRUE(est.has_value()) << est.error().message;
  const MotionCalibration& j = est->joint;
  ASSERT_TRUE(j.success) << j.message;
  ASSERT_EQ(j.covariance.rows(), 9);
  for (int i = 0; i < 3; ++i)
    EXPECT_LT(std::abs(j.geometry.velocity[i] - scene().geometry.velocity[i]), 4 * j.stddev(i)) << "V " << i;
  auto crlb = motion_crlb(rig(), scene().geometry, m->observations, est->options);
  ASSERT_TRUE(crlb.has_value()) << crlb.error().message;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(j.stddev(i) / std::sqrt((*crlb)(i, i)), 1.0, 0.1) << "V " << i;
  // The edges are what pin V: the frames alone are less precise.
  ASSERT_TRUE(est->frames_only.has_value());
  EXPECT_LT(j.stddev(0), est->frames_only->stddev(0));
  MotionOutputsOptions oo;
  oo.clock = scene().clock;
  MotionCalibration truth;
  truth.geometry = scene().geometry;
  auto along = motion_outputs(j, oo);
  auto along_truth = motion_outputs(truth, oo);
  ASSERT_TRUE(along && along_truth);
  const double e = along->along_track_mm_per_line.value - along_truth->along_track_mm_per_line.value;
  std::printf("noisy pattern scan: edge sigma %.4f px, frame sigma %.4f px; V_x %.3e +- %.1e (truth %.3e, frames-only +- %.1e); "
              "along-track error %.2e mm (sigma %.1e)\n",
              est->options.edge_sigma_px, est->options.frame_sigma_px, j.geometry.velocity.x(), j.stddev(0), scene().geometry.velocity.x(),
              est->frames_only->stddev(0), e, along->along_track_mm_per_line.sigma);
  EXPECT_LT(std::abs(e), 4 * along->along_track_mm_per_line.sigma);
  // With the line intrinsics refined too (f, v0, k1: the rows' edges see the whole sensor span the
  // pattern covers), at the noise just estimated.
  MotionOptions with_intrinsics = est->options;
  with_intrinsics.refine_line_intrinsics = true;
  auto ji = calibrate_motion_joint(rig(), m->observations, with_intrinsics, j.geometry);
  ASSERT_TRUE(ji.has_value()) << ji.error().message;
  ASSERT_EQ(ji->covariance.rows(), 12);
  const LineScanIntrinsics& in = scene().geometry.intrinsics;
  std::printf("  intrinsics refined: f %.2f +- %.2f (truth %.1f), v0 %.4f +- %.2g (truth %.1f), V_x +- %.1e\n", ji->geometry.intrinsics.f,
              ji->stddev(9), in.f, ji->geometry.intrinsics.v0, ji->stddev(10), in.v0, ji->stddev(0));
  EXPECT_LT(std::abs(ji->geometry.intrinsics.f - in.f), 4 * ji->stddev(9));
  EXPECT_LT(std::abs(ji->geometry.intrinsics.v0 - in.v0), 4 * ji->stddev(10));
  for (int i = 0; i < 3; ++i)
    EXPECT_LT(std::abs(ji->geometry.velocity[i] - scene().geometry.velocity[i]), 4 * ji->stddev(i)) << "V " << i;
}

TEST(PatternScan, NeedsTwoFramesAndThePatternInTheScan) {
  const RenderedScan& scan = rendered(false);
  auto frames = frames_of(scan);
  frames.resize(1);
  auto one = measure_pattern_scan(scan.image, frames, scene().pattern, rig(), MotionOptions{}, {"scan.png", "frame.png"});
  ASSERT_FALSE(one.has_value());
  EXPECT_NE(one.error().message.find("needs 2"), std::string::npos) << one.error().message;
  // A blank scan: the frames find the pattern, the rows do not.
  const cv::Mat blank(scan.image.size(), scan.image.type(), cv::Scalar(30000));
  auto none = measure_pattern_scan(blank, frames_of(scan), scene().pattern, rig(), MotionOptions{}, {"blank.png"});
  ASSERT_FALSE(none.has_value());
  EXPECT_EQ(none.error().code, ErrorCode::kNotFound);
  EXPECT_NE(none.error().message.find("blank.png: the pattern's 6 edges were found in 0 rows"), std::string::npos) << none.error().message;
}

}  // namespace
}  // namespace lscal

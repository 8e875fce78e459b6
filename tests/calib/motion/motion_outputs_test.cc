// Derived outputs of a motion calibration (motion/motion_outputs.h) against closed-form truths.
#include <cmath>

#include <gtest/gtest.h>

#include "calib/motion/motion_fixture.h"
#include "lscal/calib/motion/motion_outputs.h"
#include "lscal/calib/motion/rectification.h"

namespace lscal {
namespace {

// A board facing the camera 1 m away (target axes = line axes), moving straight across the view
// plane: along-track = |V|, across-track = Z / f at v0, no shear.
MotionCalibration facing_board(const Eigen::Vector3d& velocity) {
  MotionCalibration m;
  m.geometry.intrinsics.f = 5000;
  m.geometry.intrinsics.v0 = 1024;
  m.geometry.line_from_target = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.1, -0.05, 1.0));
  m.geometry.velocity = velocity;
  m.parameters = motion_parameters(m.geometry, false);
  return m;
}

TEST(MotionOutputs, PixelSizesShearAndSquarePixelSettings) {
  const MotionCalibration m = facing_board({1e-4, 0, 0});
  MotionOutputsOptions o;
  o.working_distance_m = 0.5;
  o.clock.kind = LineClock::Kind::kTime;
  o.clock.line_rate_hz = 10000;
  o.speed_m_per_s = 1.0;
  auto out = motion_outputs(m, o);
  ASSERT_TRUE(out) << out.error().message;
  EXPECT_NEAR(out->along_track_mm_per_line.value, 0.1, 1e-12);
  EXPECT_NEAR(out->across_track_mm_per_px.value, 0.2, 1e-12);
  EXPECT_NEAR(out->across_track_at_distance_mm_per_px.value, 0.1, 1e-12);
  EXPECT_NEAR(out->shear_deg.value, 0.0, 1e-9);
  // Square pixels at 1 m/s: 0.2 mm per line, 5000 lines per second.
  EXPECT_NEAR(out->square_pixel_line_rate_hz.value, 5000, 1e-6);
  EXPECT_TRUE(std::isnan(out->along_track_mm_per_line.sigma));  // no covariance given
  EXPECT_TRUE(std::isnan(out->along_track_mm_per_tick.value));   // a time clock has no encoder pulse
  o.clock.kind = LineClock::Kind::kEncoder;
  o.clock.metres_per_tick = 2.5e-5;
  o.clock.encoder_divider = 4;  // the scan's: 4 pulses of 25 um per 0.1 mm line
  out = motion_outputs(m, o);
  ASSERT_TRUE(out) << out.error().message;
  EXPECT_NEAR(out->along_track_mm_per_tick.value, 0.025, 1e-12);
  EXPECT_EQ(out->along_track_mm_per_tick.unit, std::string("mm/tick"));
  EXPECT_NEAR(out->square_pixel_encoder_divider.value, 8.0, 1e-9);
  EXPECT_EQ(out->encoder_divider, 8);
  EXPECT_NEAR(out->encoder_aspect, 1.0, 1e-9);
}

TEST(MotionOutputs, ShearOfAnObliqueMotionAndSigmaFromTheCovariance) {
  // The motion 5 degrees off the view-plane normal, along the optical axis; along-track on the
  // facing board is then |V| cos(5 deg) (the component in the board's plane).
  const double a = 5.0 * M_PI / 180.0;
  MotionCalibration m = facing_board({1e-4 * std::cos(a), 0, 1e-4 * std::sin(a)});
  m.covariance = Eigen::MatrixXd::Zero(9, 9);
  m.covariance(0, 0) = 1e-16;  // sigma(V_x) = 1e-8 m/line
  MotionOutputsOptions o;
  o.speed_m_per_s = 1.0;
  auto out = motion_outputs(m, o);
  ASSERT_TRUE(out) << out.error().message;
  EXPECT_NEAR(out->shear_deg.value, 5.0, 1e-9);
  EXPECT_NEAR(out->along_track_mm_per_line.value, 0.1 * std::cos(a), 1e-9);
  // Only V_x uncertain: along-track's sigma is |d along / d V_x| * 1e-8 m = 1e-5 mm.
  EXPECT_NEAR(out->along_track_mm_per_line.sigma, 1e-5, 1e-7);
  EXPECT_NEAR(out->velocity_mm_per_line[0].sigma, 1e-5, 1e-9);
  EXPECT_NEAR(out->velocity_mm_per_line[1].sigma, 0.0, 1e-12);
  o.clock.kind = LineClock::Kind::kEncoder;
  EXPECT_FALSE(motion_outputs(m, o));  // no metres_per_tick
  o.clock.metres_per_tick = 5e-5;
  o.clock.encoder_divider = 2;
  out = motion_outputs(m, o);
  ASSERT_TRUE(out) << out.error().message;
  EXPECT_NEAR(out->along_track_mm_per_tick.value, out->along_track_mm_per_line.value / 2, 1e-15);
  EXPECT_NEAR(out->along_track_mm_per_tick.sigma, out->along_track_mm_per_line.sigma / 2, 1e-15);
}

TEST(MotionOutputs, TargetPositionCovarianceFollowsTheCalibration) {
  // Facing board, V = (1e-4, 0, 0): row u sees X = -(t_x + u V_x), and v0 sees Y = -t_y. Only V_x
  // uncertain: the position's sigma along X is u * sigma(V_x), across it 0.
  MotionCalibration m = facing_board({1e-4, 0, 0});
  m.covariance = Eigen::MatrixXd::Zero(9, 9);
  m.covariance(0, 0) = 1e-16;
  auto p = scan_to_target_with_covariance(m, {1500.0, 1024.0});
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_NEAR(p->xy.x(), -(-0.1 + 1500 * 1e-4), 1e-12);
  EXPECT_NEAR(p->xy.y(), 0.05, 1e-12);
  auto exact = scan_to_target(m.geometry, {1500.0, 1024.0});
  ASSERT_TRUE(exact);
  EXPECT_NEAR((p->xy - *exact).norm(), 0.0, 1e-15);
  EXPECT_NEAR(std::sqrt(p->covariance(0, 0)), 1500 * 1e-8, 1e-11);
  EXPECT_NEAR(p->covariance(1, 1), 0.0, 1e-24);
  // The rectification's sigma-map covariance at that target point is the same computation.
  auto at_xy = position_covariance(m.geometry, m.covariance, p->xy);
  ASSERT_TRUE(at_xy) << at_xy.error().message;
  EXPECT_NEAR((*at_xy - p->covariance).norm(), 0.0, 1e-20);
  // And the summary a person reads.
  MotionOutputsOptions o;
  o.speed_m_per_s = 1.0;
  auto out = motion_outputs(m, o);
  ASSERT_TRUE(out);
  const std::string text = motion_summary_text(m, *out, o);
  EXPECT_NE(text.find("along-track pixel size on the target 0.100000 +- 0.000010 mm/line"), std::string::npos) << text;
  EXPECT_NE(text.find("line rate 5000.0"), std::string::npos) << text;
}

}  // namespace
}  // namespace lscal

// Rig file: round trip (with and without a calibration) and errors that name the key.
#include "lscal/calib/session/rig_file.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "support/session_support.h"

namespace lscal {
namespace {

RigFile calibrated_rig() {
  RigFile rig = testing::small_rig();
  rig.frame_camera.params[FrameCamera::kK1] = -0.12;
  rig.frame_camera.params[FrameCamera::kP2] = 1e-4;
  rig.line_pixel_pitch_um = 7.0;
  RigCalibration c;
  c.camera.intrinsics.f = 5012.25;
  c.camera.intrinsics.v0 = 1019.5;
  c.camera.intrinsics.distortion = LineDistortion::kK1;
  c.camera.intrinsics.k = {0.0, 0.0123, 0.0, 0.0};
  c.camera.intrinsics.sensor_pixels = rig.line_sensor_pixels;
  c.camera.line_from_frame = Rigid3d::from_rotation_vector({0.01, -0.02, 0.003}, {0.001, -0.1, 0.002});
  c.f_stddev_px = 1.5;
  c.v0_stddev_px = 0.7;
  c.session = "2026-12-13-bench";
  c.calibrated_utc = "2026-12-13T12:00:00Z";
  rig.calibration = c;
  return rig;
}

TEST(RigFile, RoundTrip) {
  const RigFile rig = calibrated_rig();
  const std::string yaml = rig_to_yaml(rig);
  auto back = parse_rig_yaml(yaml, "rig.yaml");
  ASSERT_TRUE(back) << back.error().message << "\n" << yaml;
  EXPECT_EQ(back->rig_id, rig.rig_id);
  EXPECT_EQ(back->frame_camera.width, rig.frame_camera.width);
  for (int i = 0; i < FrameCamera::kNumParams; ++i)
    EXPECT_DOUBLE_EQ(back->frame_camera.params[static_cast<size_t>(i)], rig.frame_camera.params[static_cast<size_t>(i)]) << i;
  EXPECT_EQ(back->line_sensor_pixels, rig.line_sensor_pixels);
  EXPECT_EQ(back->frame_camera_id, rig.frame_camera_id);
  EXPECT_DOUBLE_EQ(*back->nominal_f_px, *rig.nominal_f_px);
  ASSERT_TRUE(back->calibration);
  const auto& a = back->calibration->camera;
  const auto& b = rig.calibration->camera;
  EXPECT_DOUBLE_EQ(a.intrinsics.f, b.intrinsics.f);
  EXPECT_DOUBLE_EQ(a.intrinsics.v0, b.intrinsics.v0);
  EXPECT_EQ(a.intrinsics.distortion, LineDistortion::kK1);
  EXPECT_DOUBLE_EQ(a.intrinsics.k[1], 0.0123);
  EXPECT_LT((a.line_from_frame.rotation_vector() - b.line_from_frame.rotation_vector()).norm(), 1e-12);
  EXPECT_LT((a.line_from_frame.translation - b.line_from_frame.translation).norm(), 1e-12);
  EXPECT_EQ(back->calibration->session, "2026-12-13-bench");
  // Units and models are spelled out in the file.
  for (const char* key : {"model: opencv", "fx_px:", "sensor_pixels:", "distortion_model: k1", "rotation_vector_rad:", "translation_m:"})
    EXPECT_NE(yaml.find(key), std::string::npos) << key;
}

TEST(RigFile, UncalibratedRigHasNoCalibrationSection) {
  auto back = parse_rig_yaml(rig_to_yaml(testing::small_rig()), "rig.yaml");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_FALSE(back->calibration);
}

void expect_error(const std::string& yaml, const std::vector<std::string>& needles) {
  auto r = parse_rig_yaml(yaml, "my-rig.yaml");
  ASSERT_FALSE(r) << yaml;
  for (const auto& n : needles) EXPECT_NE(r.error().message.find(n), std::string::npos) << r.error().message << " lacks " << n;
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(RigFile, ErrorsNameFileAndKey) {
  const std::string good = rig_to_yaml(calibrated_rig());
  expect_error("frame_camera: [1, 2", {"my-rig.yaml", "not valid YAML"});
  expect_error(replaced(good, "format: lscal-rig", "format: other"), {"my-rig.yaml", "format", "not an lscal rig file"});
  expect_error(replaced(good, "format_version: 1", "format_version: 2"), {"format_version", "not supported"});
  expect_error(replaced(good, "fy_px:", "fyy_px:"), {"my-rig.yaml", "frame_camera.fy_px", "missing"});
  expect_error(replaced(good, "sensor_pixels: 256", "sensor_pixels: many"), {"line_camera.sensor_pixels", "integer"});
  expect_error(replaced(good, "sensor_pixels: 256", "sensor_pixels: -3"), {"line_camera.sensor_pixels", "positive"});
  expect_error(replaced(good, "model: opencv", "model: fisheye"), {"frame_camera.model", "fisheye"});
  expect_error(replaced(good, "k1: -0.12", "q9: -0.12"), {"frame_camera.distortion.q9", "unknown coefficient"});
  expect_error(replaced(good, "distortion_model: k1", "distortion_model: banana"), {"calibration.distortion_model", "banana"});
  expect_error(replaced(good, "translation_m:", "translation_mm:"), {"calibration.line_from_frame.translation_m"});
}

// The rig's geometry decides which sensor end sees L1; the rig file records it.
TEST(RigFile, RecordsWhichEndSeesFeatureLineOne) {
  RigFile rig = testing::small_rig();
  auto low = parse_rig_yaml(rig_to_yaml(rig), "rig.yaml");
  ASSERT_TRUE(low) << low.error().message;
  EXPECT_FALSE(low->l1_at_high_v);
  rig.l1_at_high_v = true;
  const std::string yaml = rig_to_yaml(rig);
  EXPECT_NE(yaml.find("l1_end: high_v"), std::string::npos) << yaml;
  auto high = parse_rig_yaml(yaml, "rig.yaml");
  ASSERT_TRUE(high) << high.error().message;
  EXPECT_TRUE(high->l1_at_high_v);
  auto bad = parse_rig_yaml(replaced(yaml, "l1_end: high_v", "l1_end: middle"), "my-rig.yaml");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("line_camera.l1_end"), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find("low_v or high_v"), std::string::npos) << bad.error().message;
}

// The calibrated rig with the joint covariance of its 9 parameters (f, v0, k1, r1..r3, t1..t3).
RigFile rig_with_covariance() {
  RigFile rig = calibrated_rig();
  RigCalibration& c = *rig.calibration;
  c.covariance.names = {"f", "v0", "k1", "r1", "r2", "r3", "t1", "t2", "t3"};
  for (const auto& n : c.covariance.names) c.covariance.units.push_back(n[0] == 'r' ? "rad" : n[0] == 't' ? "m" : n == "k1" ? "1" : "px");
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(9, 9);
  for (int i = 0; i < 8; ++i) A(i + 1, i) = 0.3;  // correlated neighbours
  const Eigen::VectorXd s = (Eigen::VectorXd(9) << 1.5, 0.7, 1e-4, 1e-4, 2e-4, 3e-5, 1e-4, 2e-4, 5e-4).finished();
  c.covariance.covariance = s.asDiagonal() * (A * A.transpose()) * s.asDiagonal();
  c.covariance.values.resize(9);
  c.covariance.valid = true;
  c.edge_variance_factor = 1.7;
  c.marker_variance_factor = 0.8;
  c.edge_redundancy = 31.5;
  c.marker_redundancy = 54.25;
  rig.accuracy = AccuracyTarget{0.05, 0.8};
  return rig;
}

TEST(RigFile, CarriesTheFullCovarianceWithNamesAndUnits) {
  const RigFile rig = rig_with_covariance();
  const std::string yaml = rig_to_yaml(rig);
  auto back = parse_rig_yaml(yaml, "rig.yaml");
  ASSERT_TRUE(back) << back.error().message << "\n" << yaml;
  const ParameterCovariance& a = back->calibration->covariance;
  const ParameterCovariance& b = rig.calibration->covariance;
  ASSERT_TRUE(a.valid);
  EXPECT_EQ(a.names, b.names);
  EXPECT_EQ(a.units, b.units);
  ASSERT_EQ(a.covariance.rows(), 9);
  EXPECT_LT((a.covariance - b.covariance).cwiseAbs().maxCoeff(), 1e-11 * b.covariance.cwiseAbs().maxCoeff());
  // The values are the calibration's own, by name.
  EXPECT_DOUBLE_EQ(a.value("f"), 5012.25);
  EXPECT_DOUBLE_EQ(a.value("k1"), 0.0123);
  EXPECT_NEAR(a.value("r2"), -0.02, 1e-12);
  EXPECT_NEAR(a.value("t2"), -0.1, 1e-12);
  EXPECT_DOUBLE_EQ(back->calibration->edge_variance_factor, 1.7);
  EXPECT_DOUBLE_EQ(back->calibration->marker_variance_factor, 0.8);
  EXPECT_DOUBLE_EQ(back->calibration->edge_redundancy, 31.5);
  EXPECT_DOUBLE_EQ(back->calibration->marker_redundancy, 54.25);
  ASSERT_TRUE(back->accuracy);
  EXPECT_DOUBLE_EQ(back->accuracy->position_mm, 0.05);
  EXPECT_DOUBLE_EQ(back->accuracy->working_distance_m, 0.8);
}

TEST(RigFile, OpenCvFileStorageReadsTheCovarianceMatrix) {
  const RigFile rig = rig_with_covariance();
  cv::FileStorage fs(rig_to_yaml(rig), cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  ASSERT_TRUE(fs.isOpened());
  const cv::FileNode cov = fs["calibration"]["covariance"];
  cv::Mat m;
  cov["matrix"] >> m;
  ASSERT_EQ(m.rows, 9);
  ASSERT_EQ(m.cols, 9);
  ASSERT_EQ(m.type(), CV_64F);
  const Eigen::MatrixXd& c = rig.calibration->covariance.covariance;
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 9; ++j) EXPECT_NEAR(m.at<double>(i, j), c(i, j), 1e-11 * std::abs(c(0, 0))) << i << "," << j;
  std::vector<std::string> names, units;
  cov["parameters"] >> names;
  cov["units"] >> units;
  EXPECT_EQ(names, rig.calibration->covariance.names);
  EXPECT_EQ(units, rig.calibration->covariance.units);
  EXPECT_EQ(static_cast<std::string>(fs["rig_id"]), rig.rig_id);
  EXPECT_DOUBLE_EQ(static_cast<double>(fs["calibration"]["f_px"]), 5012.25);
}

TEST(RigFile, AnOldRigFileWithoutCovarianceStillReads) {
  // As lscal wrote rig files before the covariance: no YAML directive, no covariance, no factors.
  std::string old = rig_to_yaml(calibrated_rig());
  old = replaced(old, "%YAML 1.2\n---\n", "");
  const size_t at = old.find("  noise_variance_factors:");
  ASSERT_NE(at, std::string::npos);
  old.erase(at, old.find('\n', old.find("markers:", at)) + 1 - at);
  const size_t nr = old.find("  noise_redundancy:");
  ASSERT_NE(nr, std::string::npos);
  old.erase(nr, old.find('\n', old.find("markers:", nr)) + 1 - nr);
  ASSERT_EQ(old.find("redundancy"), std::string::npos) << old;
  ASSERT_EQ(old.find("covariance"), std::string::npos) << old;
  auto back = parse_rig_yaml(old, "old-rig.yaml");
  ASSERT_TRUE(back) << back.error().message << "\n" << old;
  ASSERT_TRUE(back->calibration);
  EXPECT_FALSE(back->calibration->covariance.valid);
  EXPECT_DOUBLE_EQ(back->calibration->edge_variance_factor, 1.0);
  EXPECT_DOUBLE_EQ(back->calibration->edge_redundancy, 0.0);  // exact: verify keeps its chi-square tests
  EXPECT_DOUBLE_EQ(back->calibration->camera.intrinsics.f, 5012.25);
}

TEST(RigFile, CovarianceErrorsNameTheKey) {
  const std::string good = rig_to_yaml(rig_with_covariance());
  expect_error(replaced(good, "rows: 9", "rows: 8"), {"my-rig.yaml", "calibration.covariance.matrix", "9 x 9"});
  expect_error(replaced(good, "parameters: [\"f\", \"v0\",", "parameters: [\"f\", \"focal\","), {"calibration.covariance", "focal"});
  expect_error(replaced(good, "units: [\"px\", \"px\",", "units: [\"px\", \"mm\","), {"calibration.covariance.units", "v0", "px"});
  expect_error(replaced(good, "\"k1\", \"r1\"", "\"k2\", \"r1\""), {"calibration.covariance", "k2", "k1"});
  expect_error(replaced(good, "dt: d", "dt: f"), {"calibration.covariance.matrix.dt", "double"});
  expect_error(replaced(good, "edges: 1.7", "edges: -1"), {"calibration.noise_variance_factors", "positive"});
  expect_error(replaced(good, "edges: 31.5", "edges: -2"), {"my-rig.yaml", "calibration.noise_redundancy", "degrees of freedom"});
  // Not a covariance: a negative variance.
  expect_error(replaced(good, "data: [", "data: [-"), {"calibration.covariance.matrix", "variance of f", "positive"});
}

RigFile rig_with_motion() {
  RigFile rig = calibrated_rig();
  MotionCalibration m;
  m.estimator = "joint";
  m.geometry.intrinsics = rig.calibration->camera.intrinsics;
  m.geometry.velocity = {1.0e-4, 3.0e-6, -2.0e-6};
  m.geometry.line_from_target = Rigid3d::from_rotation_vector({0.12, -0.15, 0.05}, {-0.2, -0.17, 0.98});
  m.parameter_names = {"V_x", "V_y", "V_z", "r1", "r2", "r3", "t1", "t2", "t3"};
  m.parameter_units = {"m/line", "m/line", "m/line", "rad", "rad", "rad", "m", "m", "m"};
  Eigen::MatrixXd A = Eigen::MatrixXd::Random(9, 9);
  const Eigen::VectorXd scale = (Eigen::VectorXd(9) << 1e-9, 1e-9, 1e-9, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4).finished();
  m.covariance = scale.asDiagonal() * (A * A.transpose() + Eigen::MatrixXd::Identity(9, 9)) * scale.asDiagonal();
  RigMotion rm = rig_motion(m);
  LineClock clock;
  clock.kind = LineClock::Kind::kEncoder;
  clock.metres_per_tick = 2.5e-5;
  clock.encoder_divider = 4;
  rm.clock = clock;
  rm.session = "2026-12-23-conveyor";
  rig.motion = rm;
  return rig;
}

TEST(RigFile, MotionSectionRoundTripsWithItsCovariance) {
  const RigFile rig = rig_with_motion();
  const std::string yaml = rig_to_yaml(rig);
  auto back = parse_rig_yaml(yaml, "rig.yaml");
  ASSERT_TRUE(back) << back.error().message << "\n" << yaml;
  ASSERT_TRUE(back->motion);
  const RigMotion& a = *back->motion;
  const RigMotion& b = *rig.motion;
  EXPECT_EQ(a.estimator, "joint");
  EXPECT_LT((a.velocity_m_per_line - b.velocity_m_per_line).norm(), 1e-15);
  EXPECT_LT((a.line_from_target.translation - b.line_from_target.translation).norm(), 1e-12);
  EXPECT_LT(a.line_from_target.rotation.angularDistance(b.line_from_target.rotation), 1e-12);
  ASSERT_TRUE(a.clock);
  EXPECT_EQ(a.clock->kind, LineClock::Kind::kEncoder);
  EXPECT_EQ(a.clock->encoder_divider, 4);
  EXPECT_EQ(a.covariance_names, b.covariance_names);
  ASSERT_EQ(a.covariance.rows(), 9);
  EXPECT_LT((a.covariance - b.covariance).norm(), 1e-11 * b.covariance.norm());
  EXPECT_EQ(a.session, "2026-12-23-conveyor");
  // And back into a calibration the motion outputs can use.
  const MotionCalibration m = motion_calibration(a, back->calibration->camera.intrinsics);
  EXPECT_EQ(m.covariance.rows(), 9);
  EXPECT_LT((m.geometry.velocity - b.velocity_m_per_line).norm(), 1e-15);
  // cv::FileStorage reads the matrix.
  cv::FileStorage fs(yaml, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  cv::Mat cm;
  fs["motion"]["covariance"]["matrix"] >> cm;
  EXPECT_EQ(cm.rows, 9);
  EXPECT_FALSE(parse_rig_yaml(rig_to_yaml(calibrated_rig()), "rig.yaml")->motion);
  // The static calibration the motion estimators take.
  auto st = static_calibration(*back);
  ASSERT_TRUE(st) << st.error().message;
  EXPECT_DOUBLE_EQ(st->camera.intrinsics.f, 5012.25);
  EXPECT_EQ(st->camera.intrinsics.sensor_pixels, rig.line_sensor_pixels);
  EXPECT_EQ(st->frame_camera.width, rig.frame_camera.width);
  EXPECT_FALSE(static_calibration(testing::small_rig()));
}

TEST(RigFile, MotionErrorsNameTheKey) {
  const std::string good = rig_to_yaml(rig_with_motion());
  ASSERT_NE(good.find("velocity_m_per_line: [0.0001, 3e-06, -2e-06]"), std::string::npos) << good;
  expect_error(replaced(good, "velocity_m_per_line: [0.0001, 3e-06, -2e-06]", "velocity_m_per_line: [0.0001, 3e-06]"),
               {"my-rig.yaml", "motion.velocity_m_per_line", "3 numbers"});
  // Motion inside the view plane.
  expect_error(replaced(good, "velocity_m_per_line: [0.0001,", "velocity_m_per_line: [1e-09,"),
               {"motion.velocity_m_per_line", "view plane"});
  expect_error(replaced(good, "kind: encoder", "kind: sometimes"), {"motion.clock.kind", "sometimes"});
  expect_error(replaced(good, "encoder_divider: 4", "encoder_divider: 0"), {"motion.clock", "encoder_divider"});
  expect_error(replaced(good, "parameters: [\"V_x\", \"V_y\"", "parameters: [\"V_y\", \"V_x\""),
               {"motion.covariance.parameters[0]", "V_y"});
  expect_error(replaced(good, "units: [\"m/line\",", "units: [\"mm/line\","), {"motion.covariance.units", "V_x"});
  expect_error(replaced(good, "translation_m: [-0.2", "translation_m: [abc"), {"motion.line_from_target.translation_m"});
}

}  // namespace
}  // namespace lscal

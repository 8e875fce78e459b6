#include <gtest/gtest.h>

#include "lscal/calib/estimate/closed_form.h"
#include "support/test_support.h"

namespace lscal {
namespace {

class ClosedForm : public ::testing::TestWithParam<ClosedFormMethod> {};

TEST_P(ClosedForm, ExactOnNoiseFreeData) {
  const SimulatedRig rig = testing::paper_rig_without_distortion();
  const CalibrationInput input = testing::paper_input(rig, {1, 2, 3, 4, 5, 6, 7}, {0.5, 0.5}, 0);
  auto corr = build_correspondences(input);
  ASSERT_TRUE(corr) << corr.error().message;
  ClosedFormOptions o;
  o.method = GetParam();
  auto est = closed_form_estimate(*corr, o);
  ASSERT_TRUE(est) << est.error().message;
  testing::expect_camera_near(est->camera, rig.line_camera, 1e-9);
  EXPECT_LT(est->rms_px, 1e-6);
}

TEST_P(ClosedForm, ExactForAGeneralRig) {
  SimulatedRig rig = testing::paper_rig_without_distortion();
  rig.line_camera.line_from_frame =
      Rigid3d::from_rotation_vector(Eigen::Vector3d(0.02, -0.03, 0.05), Eigen::Vector3d(0.01, -0.05, 0.01));
  rig.line_camera.intrinsics.f = 4321;
  rig.line_camera.intrinsics.v0 = 987;
  const CalibrationInput input = testing::paper_input(rig, {1, 4, 5, 8}, {0.5, 0.5}, 0);
  auto corr = build_correspondences(input);
  ASSERT_TRUE(corr) << corr.error().message;
  ClosedFormOptions o;
  o.method = GetParam();
  auto est = closed_form_estimate(*corr, o);
  ASSERT_TRUE(est) << est.error().message;
  testing::expect_camera_near(est->camera, rig.line_camera, 1e-9);
}

TEST_P(ClosedForm, NormalisationMattersUnderNoise) {
  // Hartley normalisation: the normalised solution is at least as accurate on noisy data.
  const SimulatedRig rig = testing::paper_rig_without_distortion();
  double err_norm = 0, err_raw = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const CalibrationInput input = testing::paper_input(rig, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, {0.2, 0.2}, seed);
    auto corr = build_correspondences(input);
    ASSERT_TRUE(corr);
    ClosedFormOptions o;
    o.method = GetParam();
    auto a = closed_form_estimate(*corr, o);
    o.normalise = false;
    auto b = closed_form_estimate(*corr, o);
    ASSERT_TRUE(a && b);
    err_norm += std::abs(a->camera.intrinsics.f - rig.line_camera.intrinsics.f);
    err_raw += std::abs(b->camera.intrinsics.f - rig.line_camera.intrinsics.f);
  }
  EXPECT_LE(err_norm, err_raw * 1.05);
}

INSTANTIATE_TEST_SUITE_P(Methods, ClosedForm, ::testing::Values(ClosedFormMethod::kPaper, ClosedFormMethod::kGeneral));

TEST(ClosedForm, PaperVariantRefusesWhenR11Vanishes) {
  // A line-scan camera rotated 90 deg about Z: its view plane contains the frame X axis, so
  // r11 = 0 and eqs 21-26 divide by zero. The general variant has no such singularity.
  SimulatedRig rig = testing::paper_rig_without_distortion();
  rig.line_camera.line_from_frame =
      Rigid3d::from_rotation_vector(Eigen::Vector3d(0, 0, M_PI / 2), Eigen::Vector3d(0.0, 0.0, 0.0));
  // Poses with the pattern turned too, so that the cut crosses the triangles.
  std::vector<Rigid3d> poses;
  for (int j : {1, 2, 3, 4, 5}) {
    const Rigid3d p = paper_pose(rig.pattern, j);
    const Rigid3d turn = Rigid3d::from_rotation_vector(Eigen::Vector3d(0, 0, M_PI / 2), Eigen::Vector3d::Zero());
    poses.push_back(turn * p);
  }
  auto input = simulate_observations(rig, poses, {0.5, 0.5}, nullptr);
  ASSERT_TRUE(input) << input.error().message;
  auto corr = build_correspondences(*input);
  ASSERT_TRUE(corr) << corr.error().message;
  ClosedFormOptions paper;
  paper.method = ClosedFormMethod::kPaper;
  auto bad = closed_form_estimate(*corr, paper);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("r11"), std::string::npos);
  auto good = closed_form_estimate(*corr);
  ASSERT_TRUE(good) << good.error().message;
  // This geometry (cuts along the pattern's X axis) is less well conditioned than the paper's.
  testing::expect_camera_near(good->camera, rig.line_camera, 1e-8);
}

TEST(ClosedForm, DegenerateInputIsAClearError) {
  const SimulatedRig rig = testing::paper_rig_without_distortion();
  const CalibrationInput input = testing::paper_input(rig, {1, 6}, {0.5, 0.5}, 0);
  auto corr = build_correspondences(input);
  ASSERT_TRUE(corr);
  Correspondences one = *corr;
  one.views.resize(1);
  auto e1 = closed_form_estimate(one);
  ASSERT_FALSE(e1);
  EXPECT_EQ(e1.error().code, ErrorCode::kDegenerate);
  EXPECT_NE(e1.error().message.find("at least 2 pattern poses"), std::string::npos);

  // The same pose twice: every cut lies on one line, the view plane is undetermined.
  Correspondences twice = one;
  twice.views.push_back(one.views[0]);
  twice.views[1].view_id = "copy";
  auto e2 = closed_form_estimate(twice);
  ASSERT_FALSE(e2);
  EXPECT_NE(e2.error().message.find("collinear"), std::string::npos);
}

}  // namespace
}  // namespace lscal

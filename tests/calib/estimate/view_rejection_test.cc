// Bad-view rejection on seeded simulations of the paper's rig: a corrupted pose is found, named
// and explained; clean sessions lose no pose; the estimate after rejection is close to the truth.
#include "lscal/calib/estimate/view_rejection.h"

#include <gtest/gtest.h>

#include "lscal/calib/estimate/uncertainty.h"
#include "support/test_support.h"

namespace lscal {
namespace {

const NoiseModel kRejectionNoise{0.1, 0.05, 1e-4};
const std::vector<int> kPoses = {1, 2, 3, 4, 5, 6, 7, 8};

TEST(ViewRejection, ChiSquareQuantileInvertsTheSurvivalFunction) {
  for (int dof : {1, 5, 18, 40})
    for (double p : {0.5, 1e-2, 1e-4}) EXPECT_NEAR(chi_square_survival(chi_square_quantile_upper(p, dof), dof), p, 1e-6 * std::max(p, 1e-3));
  EXPECT_NEAR(chi_square_quantile_upper(0.05, 1), 3.841458820694124, 1e-6);
}

TEST(ViewRejection, CleanSessionsKeepEveryView) {
  const SimulatedRig rig = paper_rig();
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const CalibrationInput input = testing::paper_input(rig, kPoses, kRejectionNoise, seed);
    auto r = calibrate_rejecting_bad_views(input);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_TRUE(r->rejected.empty()) << "seed " << seed << ": " << r->rejected[0].view_id << ": " << r->rejected[0].reason;
    EXPECT_EQ(r->accepted.size(), kPoses.size());
    EXPECT_EQ(r->tests.size(), kPoses.size());
  }
}

class CorruptedPose : public ::testing::TestWithParam<int> {};

// Kind 0: one edge mis-detected by 2 px; 1: the pattern moved between the two exposures (all
// edges of the pose shifted 1.5 px); 2: a marker mis-detected by 3 px.
TEST_P(CorruptedPose, IsRejectedAndNamedAndTheRestCalibrates) {
  const SimulatedRig rig = paper_rig();
  CalibrationInput input = testing::paper_input(rig, kPoses, kRejectionNoise, 11);
  ViewObservations& bad = input.views[3];
  switch (GetParam()) {
    case 0: bad.edges[2].v += 2.0; break;
    case 1: for (auto& e : bad.edges) e.v += 1.5; break;
    default: bad.markers[1].pixel.x() += 3.0; break;
  }
  auto r = calibrate_rejecting_bad_views(input);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->rejected.size(), 1u) << (r->rejected.size() > 1 ? r->rejected[1].view_id : "");
  EXPECT_EQ(r->rejected[0].view_id, bad.id);
  EXPECT_EQ(r->rejected[0].stage, "residual");
  EXPECT_GT(r->rejected[0].chi2, r->rejected[0].threshold);
  EXPECT_NE(r->rejected[0].reason.find("exceeds the threshold"), std::string::npos);
  EXPECT_EQ(r->accepted.size(), kPoses.size() - 1);
  EXPECT_EQ(std::count(r->accepted.begin(), r->accepted.end(), bad.id), 0);

  // The estimate from the remaining views is within 5 sigma (CRLB) of the truth.
  CalibrationInput good = input;
  good.views.erase(good.views.begin() + 3);
  std::vector<int> kept = kPoses;
  kept.erase(kept.begin() + 3);
  CalibrationState truth = true_state(rig, paper_poses(rig.pattern, kept));
  truth.camera.intrinsics.distortion = LineDistortion::kNone;
  truth.camera.intrinsics.k = {};
  auto crlb = cramer_rao_bound(good, truth, MleOptions{});
  ASSERT_TRUE(crlb);
  EXPECT_LT(std::abs(r->result.state.camera.intrinsics.f - rig.line_camera.intrinsics.f), 5 * crlb->stddev("f"));
  EXPECT_LT(std::abs(r->result.state.camera.intrinsics.v0 - rig.line_camera.intrinsics.v0), 5 * crlb->stddev("v0"));
}
INSTANTIATE_TEST_SUITE_P(Kinds, CorruptedPose, ::testing::Values(0, 1, 2));

TEST(ViewRejection, UnusablePoseIsRejectedAtTheCorrespondenceStage) {
  const SimulatedRig rig = paper_rig();
  CalibrationInput input = testing::paper_input(rig, kPoses, kRejectionNoise, 5);
  input.views[2].markers.resize(2);  // PnP needs more
  auto r = calibrate_rejecting_bad_views(input);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->rejected.size(), 1u);
  EXPECT_EQ(r->rejected[0].view_id, input.views[2].id);
  EXPECT_EQ(r->rejected[0].stage, "correspondence");
  EXPECT_FALSE(r->rejected[0].reason.empty());
}

TEST(ViewRejection, NeverDropsBelowTheMinimumNumberOfViews) {
  const SimulatedRig rig = paper_rig();
  CalibrationInput input = testing::paper_input(rig, {1, 6, 7}, kRejectionNoise, 5);
  for (auto& e : input.views[1].edges) e.v += 3.0;
  auto r = calibrate_rejecting_bad_views(input);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->accepted.size(), 3u);
  EXPECT_TRUE(r->rejected.empty());
}

TEST(ViewRejection, PaperEstimatorAfterRobustRejection) {
  const SimulatedRig rig = paper_rig();
  CalibrationInput input = testing::paper_input(rig, kPoses, kRejectionNoise, 3);
  input.views[5].edges[1].v -= 2.5;
  CalibrationOptions options;
  options.estimator = Estimator::kPaper;
  auto r = calibrate_rejecting_bad_views(input, options);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_FALSE(r->rejected.empty());
  EXPECT_EQ(r->rejected[0].view_id, input.views[5].id);
  EXPECT_NE(r->result.estimator.find("paper"), std::string::npos);
}

}  // namespace
}  // namespace lscal

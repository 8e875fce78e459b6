// Guidance: the predicted bound matches cramer_rao_bound, the suggested pose is usable and lowers
// the bound more than the paper's next pose would, and "enough" follows the targets.
#include "lscal/calib/estimate/guidance.h"

#include <gtest/gtest.h>

#include "lscal/calib/estimate/uncertainty.h"
#include "lscal/calib/simulate/simulation.h"
#include "support/test_support.h"

namespace lscal {
namespace {

const NoiseModel kGuidanceNoise{0.1, 0.05, 1e-4};

CalibrationState truth_without_k(const SimulatedRig& rig, const std::vector<Rigid3d>& poses) {
  CalibrationState s = true_state(rig, poses);
  s.camera.intrinsics.distortion = LineDistortion::kNone;
  s.camera.intrinsics.k = {};
  return s;
}

// The paper's first three poses, observed with kGuidanceNoise, and the truth to advise at.
struct FirstThreePoses {
  const SimulatedRig rig = paper_rig();
  const std::vector<int> so_far = {1, 2, 3};
  const CalibrationInput input = testing::paper_input(rig, so_far, kGuidanceNoise, 1);
  const CalibrationState state = truth_without_k(rig, paper_poses(rig.pattern, so_far));
};

TEST(Guidance, SuggestionIsUsableAndBeatsThePapersNextPose) {
  const FirstThreePoses three;
  const auto& [rig, so_far, input, state] = three;
  GuidanceOptions options;
  options.target_f_relative = 1e-6;  // never enough: always suggest
  options.target_v0_px = 1e-3;
  options.max_distortion_sigma_px = 1e9;  // f and v0 alone decide the suggestion here
  auto g = advise_next_pose(input, state, options);
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_FALSE(g->enough);
  ASSERT_TRUE(g->next);
  EXPECT_GT(g->candidates_evaluated, 100);
  EXPECT_NEAR(g->edge_sigma_px, 0.05, 1e-12);  // measured noise of the poses so far
  EXPECT_NEAR(g->marker_sigma_px, 0.1, 1e-12);
  EXPECT_FALSE(g->next->instruction.empty());

  // The bound it reports now is the CRLB of the poses so far.
  auto now = cramer_rao_bound(input, state, MleOptions{});
  ASSERT_TRUE(now);
  EXPECT_NEAR(g->sigma_f_px, now->stddev("f"), 1e-9 * now->stddev("f"));
  EXPECT_NEAR(g->sigma_v0_px, now->stddev("v0"), 1e-9 * now->stddev("v0"));

  // The suggested pose is one the rig can record, and its predicted bound is what simulation gives.
  std::vector<Rigid3d> with = paper_poses(rig.pattern, so_far);
  with.push_back(g->next->frame_from_pattern);
  auto sim = simulate_observations(rig, with, kGuidanceNoise, nullptr);
  ASSERT_TRUE(sim) << sim.error().message;
  auto after = cramer_rao_bound(*sim, truth_without_k(rig, with), MleOptions{});
  ASSERT_TRUE(after);
  EXPECT_NEAR(after->stddev("f"), g->next->predicted_sigma_f_px, 1e-6 * after->stddev("f"));
  EXPECT_LT(g->next->predicted_sigma_f_px, g->sigma_f_px);
  EXPECT_LT(g->next->predicted_sigma_v0_px, g->sigma_v0_px);

  // It reduces the bound at least as much as the paper's next pose, M4.
  auto m4 = simulate_observations(rig, paper_poses(rig.pattern, {1, 2, 3, 4}), kGuidanceNoise, nullptr);
  auto m4_bound = cramer_rao_bound(*m4, truth_without_k(rig, paper_poses(rig.pattern, {1, 2, 3, 4})), MleOptions{});
  ASSERT_TRUE(m4_bound);
  const double score_advice = std::pow(g->next->predicted_sigma_f_px / 5000 / options.target_f_relative, 2) +
                              std::pow(g->next->predicted_sigma_v0_px / options.target_v0_px, 2);
  const double score_m4 = std::pow(m4_bound->stddev("f") / 5000 / options.target_f_relative, 2) +
                          std::pow(m4_bound->stddev("v0") / options.target_v0_px, 2);
  EXPECT_LT(score_advice, score_m4);
}

// A small grid of candidate poses keeps the tests with all ten paper poses fast (ten poses make
// each bound costlier); the paper's poses cannot decide the distortion (its own test), so its
// sigma is not a target here.
GuidanceOptions small_grid_options() {
  GuidanceOptions options;
  options.tilt_deg = {-30, 30};
  options.turn_deg = {0};
  options.distance_m = {0.8, 1.2};
  options.cut_position = {0.5};
  options.sensor_position = {0.0};
  options.max_distortion_sigma_px = 1e9;
  return options;
}

TEST(Guidance, EnoughWhenBothTargetsAreMet) {
  const SimulatedRig rig = paper_rig();
  const std::vector<int> poses = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  const CalibrationInput input = testing::paper_input(rig, poses, kGuidanceNoise, 2);
  const CalibrationState state = truth_without_k(rig, paper_poses(rig.pattern, poses));
  GuidanceOptions options = small_grid_options();
  auto first = advise_next_pose(input, state, options);
  ASSERT_TRUE(first);
  options.target_f_relative = 1.01 * first->sigma_f_px / 5000;
  options.target_v0_px = 1.01 * first->sigma_v0_px;
  auto g = advise_next_pose(input, state, options);
  ASSERT_TRUE(g);
  EXPECT_TRUE(g->enough);
  EXPECT_FALSE(g->next);
  EXPECT_NE(g->summary.find("Enough"), std::string::npos);
  options.target_v0_px = 0.99 * first->sigma_v0_px;
  g = advise_next_pose(input, state, options);
  ASSERT_TRUE(g);
  EXPECT_FALSE(g->enough);
  EXPECT_TRUE(g->next);
}

// With the user's accuracy (mm on the view plane at a working distance) "enough" follows the
// predicted position error along the whole sensor, which is the full covariance's CRLB propagated
// to the plane (checked against position_error_profile of the bound itself).
TEST(Guidance, AccuracyTargetInMillimetresAlongTheWholeSensor) {
  const SimulatedRig rig = paper_rig();
  const std::vector<int> poses = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  const CalibrationInput input = testing::paper_input(rig, poses, kGuidanceNoise, 2);
  const CalibrationState state = truth_without_k(rig, paper_poses(rig.pattern, poses));
  GuidanceOptions options = small_grid_options();
  auto crlb = cramer_rao_bound(input, state, MleOptions{});
  ASSERT_TRUE(crlb);
  auto truth_profile = position_error_profile(state.camera, *crlb, 1.0);
  ASSERT_TRUE(truth_profile);
  options.accuracy = AccuracyTarget{1.01 * truth_profile->worst_mm, 1.0};
  auto g = advise_next_pose(input, state, options);
  ASSERT_TRUE(g);
  ASSERT_TRUE(g->position_error);
  EXPECT_EQ(g->position_error->points.size(), static_cast<size_t>(kProfileSamples));
  EXPECT_NEAR(g->position_error->worst_mm, truth_profile->worst_mm, 1e-9 * truth_profile->worst_mm);
  EXPECT_TRUE(g->enough) << g->summary;
  EXPECT_NE(g->summary.find("mm"), std::string::npos) << g->summary;
  // Just out of reach: not enough, and the suggested pose lowers the worst position error.
  options.accuracy.position_mm = 0.99 * truth_profile->worst_mm;
  g = advise_next_pose(input, state, options);
  ASSERT_TRUE(g);
  EXPECT_FALSE(g->enough);
  ASSERT_TRUE(g->next);
  EXPECT_LT(g->next->predicted_position_mm, truth_profile->worst_mm);
  EXPECT_NE(g->summary.find("sensor positions within it"), std::string::npos) << g->summary;
  EXPECT_NE(g->summary.find("high-v end"), std::string::npos) << g->summary;
  // The result's own report against a target (lscal calibrate): the same profile, each sensor
  // position counted against it, and the worst of each third of the sensor.
  auto met = accuracy_against_target(state.camera, *crlb, AccuracyTarget{1.01 * truth_profile->worst_mm, 1.0});
  ASSERT_TRUE(met) << met.error().message;
  EXPECT_TRUE(met->met);
  EXPECT_EQ(met->within, kProfileSamples);
  EXPECT_NEAR(met->profile.worst_mm, truth_profile->worst_mm, 1e-12 * truth_profile->worst_mm);
  const double middle = truth_profile->points[static_cast<size_t>(kProfileSamples / 2)].radius_mm;
  auto missed = accuracy_against_target(state.camera, *crlb, AccuracyTarget{middle, 1.0});
  ASSERT_TRUE(missed);
  EXPECT_FALSE(missed->met);
  int within = 0;
  for (const auto& p : truth_profile->points) within += p.radius_mm <= middle;
  EXPECT_EQ(missed->within, within);
  EXPECT_LT(missed->within, kProfileSamples);
  EXPECT_NE(missed->summary.find("NOT met"), std::string::npos) << missed->summary;
  EXPECT_NE(missed->summary.find("low-v end"), std::string::npos) << missed->summary;
  EXPECT_FALSE(accuracy_against_target(state.camera, *crlb, AccuracyTarget{}));
  GuidanceOptions bad = options;
  bad.accuracy.working_distance_m = -1;
  auto e = advise_next_pose(input, state, bad);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("working_distance"), std::string::npos) << e.error().message;
}

// One rule with the result's "Too few poses" warning, and no "enough" while the poses cannot decide
// whether the lens distorts: five poses whose edges all image below v0.
TEST(Guidance, EnoughNeedsFivePosesAndADecidableDistortion) {
  // The paper's rig sees the high-v half of the view plane only at the frame image's edge (the
  // cameras are 0.1 m apart across the view); here the frame camera looks along the view plane.
  SimulatedRig rig = paper_rig();
  rig.line_camera.line_from_frame = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1, 0, 0));
  GuidanceOptions options;
  options.target_f_relative = 0.5;  // f and v0 targets met at once
  options.target_v0_px = 1e6;
  options.tilt_deg = {-20, 0, 20};
  options.turn_deg = {0};
  options.distance_m = {1.0, 1.2};
  options.cut_position = {0.5};
  options.sensor_position = {-0.5, -0.3, 0.3, 0.5};
  std::vector<Rigid3d> low;
  for (int i = 0; i < 5; ++i)
    low.push_back(candidate_pose(rig.line_camera, rig.pattern, 0.9 + 0.1 * i, i % 2 ? 20 : -20, 0, 0.5, i % 2 ? -0.45 : -0.35));
  std::mt19937_64 rng(4);
  auto one_side = simulate_observations(rig, low, kGuidanceNoise, &rng);
  ASSERT_TRUE(one_side) << one_side.error().message;
  for (const auto& v : one_side->views)
    for (const auto& e : v.edges) ASSERT_LT(e.v, rig.line_camera.intrinsics.v0);
  auto g = advise_next_pose(*one_side, truth_without_k(rig, low), options);
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_FALSE(g->distortion_decidable) << g->sigma_distortion_px;
  EXPECT_FALSE(g->enough);
  EXPECT_NE(g->summary.find("distortion is not yet decidable"), std::string::npos) << g->summary;
  ASSERT_TRUE(g->next);
  EXPECT_GT(g->next->sensor_position, 0.0);  // the half of the sensor no edge has seen

  // Poses on both sides of v0, out towards the ends: decidable; enough from the fifth pose on.
  std::vector<Rigid3d> spread;
  for (int i = 0; i < 5; ++i)
    spread.push_back(candidate_pose(rig.line_camera, rig.pattern, 0.9 + 0.1 * i, i % 2 ? 30 : -30, 0, 0.5, i % 2 ? 0.6 : -0.6));
  auto input = simulate_observations(rig, spread, kGuidanceNoise, &rng);
  ASSERT_TRUE(input) << input.error().message;
  g = advise_next_pose(*input, truth_without_k(rig, spread), options);
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_TRUE(g->distortion_decidable) << g->sigma_distortion_px;
  EXPECT_TRUE(g->enough) << g->summary;
  input->views.pop_back();
  spread.pop_back();
  g = advise_next_pose(*input, truth_without_k(rig, spread), options);
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_FALSE(g->enough);
  EXPECT_NE(g->summary.find("4 of at least 5 poses"), std::string::npos) << g->summary;
}

TEST(Guidance, SinglePoseIsNotYetDeterminedButGetsASuggestion) {
  const SimulatedRig rig = paper_rig();
  const CalibrationInput input = testing::paper_input(rig, {1}, kGuidanceNoise, 3);
  auto g = advise_next_pose(input, truth_without_k(rig, paper_poses(rig.pattern, {1})));
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_FALSE(std::isfinite(g->sigma_f_px));
  EXPECT_FALSE(g->enough);
  ASSERT_TRUE(g->next);
  EXPECT_TRUE(std::isfinite(g->next->predicted_sigma_f_px));
  EXPECT_NE(g->summary.find("not yet determined"), std::string::npos);
}

// Whether the rig can record the advice when the operator holds it off by the hold tolerance: at
// each corner of the tolerance box (distance, tilt, turn), the simulated rig records the pose.
int corners_the_rig_rejects(const SimulatedRig& rig, const PoseSuggestion& s, const GuidanceOptions& o) {
  int rejected = 0;
  for (int corner = 0; corner < 8; ++corner) {
    const Rigid3d pose = candidate_pose(rig.line_camera, rig.pattern, s.distance_m + (corner & 1 ? 1 : -1) * o.hold_tolerance_distance_m,
                                        s.tilt_deg + (corner & 2 ? 1 : -1) * o.hold_tolerance_tilt_deg,
                                        s.turn_deg + (corner & 4 ? 1 : -1) * o.hold_tolerance_turn_deg, s.cut_position, s.sensor_position);
    rejected += !simulate_observations(rig, {pose}, kGuidanceNoise, nullptr);
  }
  return rejected;
}

// The informative poses put an edge near a sensor end or a marker near the frame's border, where a
// hand a few degrees off loses it. With a hold tolerance the advice is one the simulated rig
// records at every corner of the tolerance box; the same query without it advises a pose the rig
// rejects at some corner. (A wide box, 5 cm and 10 deg, so that it binds at these three poses.)
TEST(Guidance, AdviceStaysUsableWithinTheHoldTolerance) {
  const FirstThreePoses three;
  const auto& [rig, so_far, input, state] = three;
  GuidanceOptions held;  // sigma targets, seeking the distortion: it asks for a sensor end
  held.hold_tolerance_distance_m = 0.05;
  held.hold_tolerance_tilt_deg = held.hold_tolerance_turn_deg = 10.0;
  GuidanceOptions exact = held;
  exact.hold_tolerance_distance_m = exact.hold_tolerance_tilt_deg = exact.hold_tolerance_turn_deg = 0;
  auto g_held = advise_next_pose(input, state, held);
  auto g_exact = advise_next_pose(input, state, exact);
  ASSERT_TRUE(g_held && g_exact);
  ASSERT_TRUE(g_held->next && g_exact->next);
  EXPECT_EQ(corners_the_rig_rejects(rig, *g_held->next, held), 0) << g_held->summary;
  EXPECT_GT(corners_the_rig_rejects(rig, *g_exact->next, held), 0) << g_exact->summary;
  EXPECT_NE(g_held->summary.find("its centre near pixel"), std::string::npos) << g_held->summary;
}

TEST(Guidance, BadOptionsAndMismatchedStateAreErrors) {
  const SimulatedRig rig = paper_rig();
  const CalibrationInput input = testing::paper_input(rig, {1, 2}, kGuidanceNoise, 3);
  const CalibrationState state = truth_without_k(rig, paper_poses(rig.pattern, {1, 2}));
  GuidanceOptions bad;
  bad.cut_position = {1.5};
  EXPECT_FALSE(advise_next_pose(input, state, bad));
  GuidanceOptions negative_tolerance;
  negative_tolerance.hold_tolerance_tilt_deg = -1;
  auto refused = advise_next_pose(input, state, negative_tolerance);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("guidance.hold_tolerance"), std::string::npos) << refused.error().message;
  CalibrationState short_state = state;
  short_state.frame_from_pattern.pop_back();
  EXPECT_FALSE(advise_next_pose(input, short_state));
}

}  // namespace
}  // namespace lscal

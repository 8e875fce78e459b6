// The motion estimators (motion/motion_calibration.h) on features with exact truth.
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include "calib/motion/motion_fixture.h"
#include "lscal/calib/motion/motion_calibration.h"
#include "lscal/calib/motion/motion_cost_functions.h"
#include "lscal/calib/estimate/rig_parameters.h"

namespace lscal {
namespace {

using testing::FeatureNoise;
using testing::geometry_error;

void expect_recovered(const ScanGeometry& est, const ScanGeometry& truth, double tol, const char* what) {
  const testing::GeometryError e = geometry_error(est, truth);
  EXPECT_LT(e.velocity, tol) << what;
  EXPECT_LT(e.translation, tol) << what;
  EXPECT_LT(e.rotation_rad, tol) << what;
}

TEST(MotionCalibration, NoiseFreeFeaturesEveryEstimatorRecoversVAndPose) {
  const CalibrationState rig = testing::motion_rig();
  const ScanGeometry truth = testing::motion_truth(rig);
  const ScanObservations obs = testing::simulate_scan(rig, truth, testing::trigger_lines(), {}, nullptr, 40);
  ASSERT_GT(obs.scan_points.size(), 100u);
  ASSERT_GT(obs.edge_points.size(), 300u);
  MotionOptions o;

  auto frames = calibrate_motion_frames_only(rig, obs, o);
  ASSERT_TRUE(frames) << frames.error().message;
  expect_recovered(frames->geometry, truth, 1e-6, "frames-only");
  EXPECT_EQ(frames->covariance.rows(), 9);
  EXPECT_EQ(frames->crlb.rows(), 9);

  auto joint = calibrate_motion_joint(rig, obs, o);
  ASSERT_TRUE(joint) << joint.error().message;
  EXPECT_TRUE(joint->success) << joint->termination;
  expect_recovered(joint->geometry, truth, 1e-6, "joint");
  EXPECT_LT(joint->residuals.scan_rms, 1e-6);
  EXPECT_LT(joint->residuals.edge_rms, 1e-6);
  EXPECT_LT(joint->residuals.frame_rms, 1e-6);

  // Edges and frames only; scan corners only (started from the closed form, no frames): a single
  // planar scan leaves a one-parameter family, so that one needs the frames.
  MotionOptions edges = o;
  edges.use_scan_points = false;
  auto joint_edges = calibrate_motion_joint(rig, obs, edges, frames->geometry);
  ASSERT_TRUE(joint_edges) << joint_edges.error().message;
  expect_recovered(joint_edges->geometry, truth, 1e-6, "joint, edges + frames");

  // With the line intrinsics refined (started off by 20 px in f and 5 px in v0).
  MotionOptions refine = o;
  refine.refine_line_intrinsics = true;
  ScanGeometry start = frames->geometry;
  start.intrinsics.f += 20;
  start.intrinsics.v0 -= 5;
  auto joint_in = calibrate_motion_joint(rig, obs, refine, start);
  ASSERT_TRUE(joint_in) << joint_in.error().message;
  expect_recovered(joint_in->geometry, truth, 1e-6, "joint, intrinsics refined");
  EXPECT_NEAR(joint_in->geometry.intrinsics.f, 5000, 5000 * 1e-6);
  EXPECT_NEAR(joint_in->geometry.intrinsics.v0, 1024, 1e-3);
  EXPECT_NEAR(joint_in->geometry.intrinsics.k[1], 0.001, 1e-6);
  ASSERT_EQ(joint_in->parameter_names.size(), 12u);
  EXPECT_EQ(joint_in->parameter_names[11], "k");
  EXPECT_EQ(joint_in->covariance.rows(), 12);
}

TEST(MotionCalibration, ClosedFormFromTwoScansRecoversTheGeneralMotion) {
  const CalibrationState rig = testing::motion_rig();
  const ScanGeometry a = testing::motion_truth(rig, {0.12, -0.15, 0.05});
  const ScanGeometry b = testing::motion_truth(rig, {-0.25, 0.2, -0.3});
  const auto sa = testing::simulate_scan(rig, a, {}, {}, nullptr).scan_points;
  const auto sb = testing::simulate_scan(rig, b, {}, {}, nullptr).scan_points;
  for (bool donne : {true, false}) {
    ClosedFormMotionOptions co;
    co.donne_normalisation = donne;
    auto g = closed_form_motion_scans(rig.camera.intrinsics, {sa, sb}, co);
    ASSERT_TRUE(g) << g.error().message;
    ASSERT_EQ(g->size(), 2u);
    expect_recovered((*g)[0], a, 1e-6, donne ? "Donné, scan 1" : "Draréni, scan 1");
    expect_recovered((*g)[1], b, 1e-6, donne ? "Donné, scan 2" : "Draréni, scan 2");
  }
  // One scan with Draréni's motion (perpendicular to the sensor and the optical axis).
  const ScanGeometry d = testing::motion_truth(rig, {0.12, -0.15, 0.05}, {1e-4, 0, 0});
  auto g1 = closed_form_motion(rig.camera.intrinsics, {testing::simulate_scan(rig, d, {}, {}, nullptr).scan_points}, true);
  ASSERT_TRUE(g1) << g1.error().message;
  expect_recovered(*g1, d, 1e-6, "one scan, Draréni motion");
  // Scan corners alone, then the joint estimate from the closed form, needs a second scan or the
  // frames: one planar scan is a one-parameter family.
  ScanObservations corners_only;
  corners_only.scan_points = sa;
  auto joint = calibrate_motion_joint(rig, corners_only, MotionOptions{});
  ASSERT_FALSE(joint);
  EXPECT_NE(joint.error().message.find("one-parameter family"), std::string::npos) << joint.error().message;
}

TEST(MotionCalibration, DrareniDegeneratesForABoardParallelToTheImagePlaneDonneDoesNot) {
  const CalibrationState rig = testing::motion_rig();
  // Board parallel to the image plane (normal along the optical axis), rotated in its plane.
  const ScanGeometry a = testing::motion_truth(rig, {0.0, 0.0, 0.3}, {1e-4, 0, 0});
  std::mt19937_64 rng(7);
  FeatureNoise noise;
  noise.scan_px = 0.05;
  const auto pts = testing::simulate_scan(rig, a, {}, noise, &rng).scan_points;
  ClosedFormMotionOptions donne;
  auto gd = closed_form_motion_scans(rig.camera.intrinsics, {pts}, donne);
  ASSERT_TRUE(gd) << gd.error().message;
  const testing::GeometryError ed = geometry_error(gd->front(), a);
  EXPECT_LT(ed.velocity, 1e-3);
  EXPECT_LT(ed.translation, 1e-3);
  ClosedFormMotionOptions drareni;
  drareni.donne_normalisation = false;
  auto gr = closed_form_motion_scans(rig.camera.intrinsics, {pts}, drareni);
  if (gr) {
    const testing::GeometryError er = geometry_error(gr->front(), a);
    EXPECT_GT(std::max(er.velocity, er.translation), 100 * std::max(ed.velocity, ed.translation));
  }
  // Noise-free and exactly parallel: Draréni divides by zero and says so.
  const auto exact = testing::simulate_scan(rig, a, {}, {}, nullptr).scan_points;
  auto ge = closed_form_motion_scans(rig.camera.intrinsics, {exact}, drareni);
  ASSERT_FALSE(ge);
  EXPECT_NE(ge.error().message.find("parallel to the image plane"), std::string::npos) << ge.error().message;
  auto gde = closed_form_motion_scans(rig.camera.intrinsics, {exact}, donne);
  ASSERT_TRUE(gde);
  expect_recovered(gde->front(), a, 1e-6, "Donné, exact");
}

TEST(MotionCalibration, BadInputGetsClearErrors) {
  const CalibrationState rig = testing::motion_rig();
  MotionOptions o;
  // Motion inside the view plane.
  {
    const ScanGeometry g = testing::motion_truth(rig, {0.12, -0.15, 0.05}, {1e-4, 1e-4, 0});
    ScanGeometry inside = g;
    inside.velocity = {1e-7, 1e-4, 0};
    // The trigger poses of such a motion: frames-only finds V and refuses it.
    ScanObservations obs = testing::simulate_scan(rig, inside, {0, 600, 1200}, {}, nullptr);
    auto r = calibrate_motion_frames_only(rig, obs, o);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("inside the view plane"), std::string::npos) << r.error().message;
  }
  const ScanGeometry truth = testing::motion_truth(rig);
  // Too few corners.
  {
    std::vector<ScanPoint> few = testing::simulate_scan(rig, truth, {}, {}, nullptr).scan_points;
    few.resize(5);
    auto r = closed_form_motion(rig.camera.intrinsics, {few}, true);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("needs at least 6 corners"), std::string::npos) << r.error().message;
    ScanObservations obs;
    obs.scan_points = few;
    auto j = calibrate_motion_joint(rig, obs, o);
    ASSERT_FALSE(j);
    EXPECT_NE(j.error().message.find("scan corners"), std::string::npos) << j.error().message;
    ScanObservations frames = testing::simulate_scan(rig, truth, testing::trigger_lines(), {}, nullptr);
    frames.frames[3].points.resize(3);
    auto f = calibrate_motion_frames_only(rig, frames, o);
    ASSERT_FALSE(f);
    EXPECT_NE(f.error().message.find("trigger frame 3"), std::string::npos) << f.error().message;
  }
  // Rotation during the scan: the board turns by 0.2 degrees about its normal between triggers.
  {
    ScanObservations obs = testing::simulate_scan(rig, truth, testing::trigger_lines(), {}, nullptr);
    const Rigid3d frame_from_line = rig.camera.line_from_frame.inverse();
    const std::vector<double> lines = testing::trigger_lines();
    for (size_t j = 0; j < obs.frames.size(); ++j) {
      ScanGeometry turned = truth;
      const double angle = 0.2 * M_PI / 180.0 * lines[j] / 2400.0;
      turned.line_from_target.rotation = truth.line_from_target.rotation * Eigen::Quaterniond(
          Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
      const Rigid3d pose = frame_from_line * turned.line_from_target_at(lines[j]);
      for (FramePoint& p : obs.frames[j].points)
        p.pixel = rig.frame_camera.project(pose * Eigen::Vector3d(p.target.x(), p.target.y(), 0));
    }
    auto f = calibrate_motion_frames_only(rig, obs, o);
    ASSERT_FALSE(f);
    EXPECT_NE(f.error().message.find("rotates by 0.18"), std::string::npos) << f.error().message;
    auto j = calibrate_motion_joint(rig, obs, o, truth);
    ASSERT_FALSE(j);
    EXPECT_NE(j.error().message.find("max_rotation_deg"), std::string::npos) << j.error().message;
  }
  // A target that leaves the view: the model refuses it and a corner beyond the sensor is an error.
  {
    ScanGeometry drifting = truth;
    drifting.velocity = {1e-4, 2e-4, 0};  // 0.48 m along the sensor in 2400 lines
    auto p = project_to_scan(drifting, {0.0, 0.28});
    ASSERT_FALSE(p);
    EXPECT_NE(p.error().message.find("leaves the view"), std::string::npos) << p.error().message;
    ScanObservations obs = testing::simulate_scan(rig, truth, testing::trigger_lines(), {}, nullptr);
    obs.scan_points[0].scan.y() = 2100;
    auto j = calibrate_motion_joint(rig, obs, o);
    ASSERT_FALSE(j);
    EXPECT_NE(j.error().message.find("leaves the view"), std::string::npos) << j.error().message;
  }
}

// The velocity block in units of 0.1 mm per line for the checker, whose Ridders steps misjudge
// parameters of 1e-4 (the chain rule is the only change: J_scaled = J * scale).
class ScaledVelocity : public ceres::CostFunction {
 public:
  ScaledVelocity(ceres::CostFunction* inner, int velocity_block, double scale)
      : inner_(inner), block_(velocity_block), scale_(scale) {
    set_num_residuals(inner->num_residuals());
    *mutable_parameter_block_sizes() = inner->parameter_block_sizes();
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    std::vector<const double*> p(parameters, parameters + parameter_block_sizes().size());
    const double v[3] = {parameters[block_][0] * scale_, parameters[block_][1] * scale_, parameters[block_][2] * scale_};
    p[block_] = v;
    if (!inner_->Evaluate(p.data(), residuals, jacobians)) return false;
    if (jacobians && jacobians[block_])
      for (int i = 0; i < num_residuals() * 3; ++i) jacobians[block_][i] *= scale_;
    return true;
  }

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  int block_;
  double scale_;
};

void check_gradient(ceres::CostFunction* raw, int velocity_block, std::vector<const double*> params) {
  constexpr double kScale = 1e-4;
  std::unique_ptr<ceres::CostFunction> cost(new ScaledVelocity(raw, velocity_block, kScale));
  const double* v = params[velocity_block];
  const double scaled[3] = {v[0] / kScale, v[1] / kScale, v[2] / kScale};
  params[velocity_block] = scaled;
  ceres::NumericDiffOptions nd;
  nd.ridders_relative_initial_step_size = 1e-4;  // GradientChecker uses Ridders extrapolation
  ceres::GradientChecker checker(cost.get(), static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), nd);
  // No ProbeResults (tests/calib/estimate/gradient_test.cc: AddressSanitizer and Eigen alignment).
  EXPECT_TRUE(checker.Probe(params.data(), 1e-6, nullptr)) << "Jacobian differs from numeric differentiation";
}

TEST(MotionCostFunctions, GradientCheckerAgrees) {
  const CalibrationState rig = testing::motion_rig();
  const ScanGeometry g = testing::motion_truth(rig);
  const double fv0[2] = {5000, 1024};
  // Every coefficient non-zero (the checker's steps are relative) and a point far off the axis.
  const double k[4] = {0.002, 0.001, -0.01, 0.005};
  const Eigen::Vector3d r = g.line_from_target.rotation_vector();
  const Eigen::Vector3d t = g.line_from_target.translation;
  const Eigen::Vector3d& v = g.velocity;
  // Observations at the predictions, so the residuals are near 0 and the differences exact.
  const Eigen::Vector2d q(0.05, 0.1);
  const Eigen::Vector2d uv = *project_to_scan(g, q);
  check_gradient(ScanPointResidual::create(q, uv + Eigen::Vector2d(0.1, -0.1), 0.1), 4,
                 {fv0, k, r.data(), t.data(), v.data()});
  const Eigen::Vector3d edge(0, 1, -0.28);
  const double v_edge = predict_scan_edge(1200.0, edge, fv0, k, r.data(), t.data(), v.data());
  check_gradient(ScanEdgeResidual::create(1200, v_edge + 0.1, edge, 0.1), 4, {fv0, k, r.data(), t.data(), v.data()});
  const Rigid3d frame_from_line = rig.camera.line_from_frame.inverse();
  const Eigen::Vector2d px =
      rig.frame_camera.project(frame_from_line * (g.line_from_target_at(700) * Eigen::Vector3d(q.x(), q.y(), 0)));
  check_gradient(TriggerFrameResidual::create(700, q, px + Eigen::Vector2d(0.2, 0.2), 0.2, frame_from_line,
                                              rig.frame_camera),
                 2, {r.data(), t.data(), v.data()});
}

// 20 runs of feature noise: the joint estimate's z-scores against its stated covariance and its
// errors against the CRLB (the >= 50-run sweep is `lscal simulate --experiment motion`).
TEST(MotionCalibration, JointEstimateIsHonestAndEfficientUnderNoise) {
  const CalibrationState rig = testing::motion_rig();
  const ScanGeometry truth = testing::motion_truth(rig);
  FeatureNoise noise;
  noise.scan_px = 0.1;
  noise.edge_px = 0.1;
  noise.frame_px = 0.2;
  MotionOptions o;
  const ScanObservations design = testing::simulate_scan(rig, truth, testing::trigger_lines(), {}, nullptr, 60);
  auto crlb = motion_crlb(rig, truth, design, o);
  ASSERT_TRUE(crlb) << crlb.error().message;
  const Eigen::VectorXd p_true = motion_parameters(truth, false);
  std::mt19937_64 rng(2026);
  const int runs = 20;
  double z2 = 0;
  int nz = 0;
  Eigen::VectorXd abs_err = Eigen::VectorXd::Zero(9);
  for (int run = 0; run < runs; ++run) {
    const ScanObservations obs = testing::simulate_scan(rig, truth, testing::trigger_lines(), noise, &rng, 60);
    auto j = calibrate_motion_joint(rig, obs, o);
    ASSERT_TRUE(j) << j.error().message;
    const Eigen::VectorXd e = j->parameters - p_true;
    for (int i = 0; i < 9; ++i) {
      z2 += e[i] * e[i] / j->covariance(i, i);
      ++nz;
    }
    abs_err += e.cwiseAbs();
  }
  const double z_rms = std::sqrt(z2 / nz);
  EXPECT_GT(z_rms, 0.7);
  EXPECT_LT(z_rms, 1.4);
  // Mean absolute error of V_x within a factor of the CRLB's sqrt(2/pi) sigma (20 runs: +-35 %).
  const double mae_vx = abs_err[0] / runs;
  const double crlb_vx = std::sqrt(2.0 / M_PI) * std::sqrt((*crlb)(0, 0));
  EXPECT_LT(mae_vx, 1.5 * crlb_vx);
  EXPECT_GT(mae_vx, 0.5 * crlb_vx);
}

// The noise a user states is a guess: calibrate_motion re-runs both estimators with each group's
// noise estimated from the joint fit's residuals, so the covariance follows the data. Features with
// half the stated noise: the estimated noise is near the truth and the joint sigma(V_x) drops to
// about what the true noise gives, while --stated-noise keeps the stated one.
TEST(MotionCalibration, CalibrateMotionEstimatesTheNoiseFromTheResiduals) {
  const CalibrationState rig = testing::motion_rig();
  const ScanGeometry truth = testing::motion_truth(rig);
  FeatureNoise noise;
  noise.scan_px = 0.05;
  noise.frame_px = 0.1;
  std::mt19937_64 rng(77);
  const ScanObservations obs = testing::simulate_scan(rig, truth, testing::trigger_lines(), noise, &rng);
  MotionOptions stated;  // scan 0.1 px, frames 0.2 px: twice the truth
  auto guessed = calibrate_motion(rig, obs, stated, false);
  auto estimated = calibrate_motion(rig, obs, stated, true);
  ASSERT_TRUE(guessed) << guessed.error().message;
  ASSERT_TRUE(estimated) << estimated.error().message;
  ASSERT_TRUE(guessed->frames_only && estimated->frames_only);
  EXPECT_FALSE(guessed->noise_estimated);
  EXPECT_DOUBLE_EQ(guessed->options.scan_sigma_px, 0.1);
  EXPECT_TRUE(estimated->noise_estimated);
  // Residual RMS of ~150 corners and ~2600 frame points: within 15 % of the truth.
  EXPECT_NEAR(estimated->options.scan_sigma_px, 0.05, 0.0075);
  EXPECT_NEAR(estimated->options.frame_sigma_px, 0.1, 0.015);
  // The covariance scales with the noise: sigma(V_x) about halves; the estimate barely moves.
  const double ratio = estimated->joint.stddev(0) / guessed->joint.stddev(0);
  EXPECT_GT(ratio, 0.4);
  EXPECT_LT(ratio, 0.6);
  EXPECT_LT(std::abs(estimated->joint.parameters[0] - guessed->joint.parameters[0]), 0.5 * guessed->joint.stddev(0));
  // Under the estimated noise the error is consistent with the stated sigma (one run: |z| < 4).
  EXPECT_LT(std::abs(estimated->joint.parameters[0] - truth.velocity.x()), 4 * estimated->joint.stddev(0));
}

// The static calibration's uncertainty in V (static_uncertainty): its sensitivity A is what
// re-estimating the joint motion under a changed static calibration gives (first order), and
// A S A^T enlarges the joint covariance.
TEST(MotionCalibration, StaticUncertaintyIsTheJointEstimatesSensitivityToTheRig) {
  const CalibrationState rig = testing::motion_rig();
  const ScanGeometry truth = testing::motion_truth(rig);
  FeatureNoise noise;
  noise.scan_px = 0.1;
  noise.frame_px = 0.2;
  std::mt19937_64 rng(31);
  const ScanObservations obs = testing::simulate_scan(rig, truth, testing::trigger_lines(), noise, &rng);
  const MotionOptions options;
  auto joint = calibrate_motion_joint(rig, obs, options);
  ASSERT_TRUE(joint && joint->success) << (joint ? joint->message : joint.error().message);
  // A static calibration's covariance: sigmas of the size lscal calibrate reports, one correlation.
  ParameterCovariance S;
  S.names = {"f", "v0", "k", "r1", "r2", "r3", "t1", "t2", "t3", "frame.fx"};
  const std::vector<double> sigma = {0.5, 0.3, 2e-5, 2e-4, 2e-4, 1e-4, 2e-4, 1e-4, 3e-4, 0.5};
  const Eigen::Index n = static_cast<Eigen::Index>(sigma.size());
  S.covariance = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) S.covariance(i, i) = sigma[static_cast<size_t>(i)] * sigma[static_cast<size_t>(i)];
  S.covariance(0, 8) = S.covariance(8, 0) = 0.5 * sigma[0] * sigma[8];  // f with t3
  S.valid = true;
  auto su = static_uncertainty(rig, S, obs, options, *joint);
  ASSERT_TRUE(su) << su.error().message;
  ASSERT_EQ(su->parameters.size(), sigma.size());
  ASSERT_EQ(su->sensitivity.rows(), 9);
  // Three static errors of about half a sigma (first order: the effect on V is 30x V's own sigma
  // here, so larger errors show the second order): the joint estimate re-run under each moves as A
  // predicts.
  std::normal_distribution<double> gauss;
  const Eigen::LLT<Eigen::MatrixXd> llt(S.covariance);
  for (int draw = 0; draw < 3; ++draw) {
    Eigen::VectorXd z(n);
    for (Eigen::Index i = 0; i < n; ++i) z[i] = 0.5 * gauss(rng);
    const Eigen::VectorXd ds = llt.matrixL() * z;
    CalibrationState moved = rig;
    ASSERT_TRUE(set_rig_parameters(S.names, [&] {
                  Eigen::VectorXd v(n);
                  for (Eigen::Index i = 0; i < n; ++i)
                    v[i] = *rig_parameter(S.names[static_cast<size_t>(i)], rig.camera, rig.frame_camera) + ds[i];
                  return v;
                }(), &moved.camera, &moved.frame_camera));
    ScanGeometry start = joint->geometry;
    start.intrinsics = moved.camera.intrinsics;
    auto again = calibrate_motion_joint(moved, obs, options, start);
    ASSERT_TRUE(again) << again.error().message;
    ASSERT_TRUE(again->success) << again->message << " " << again->termination;
    const Eigen::VectorXd predicted = su->sensitivity * ds;
    const Eigen::VectorXd actual = again->parameters.head(9) - joint->parameters.head(9);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(actual[i], predicted[i], 0.02 * std::abs(predicted[i]) + 0.01 * joint->stddev(i)) << "draw " << draw << " V " << i;
  }
  // The added covariance is positive semi-definite and enlarges every sigma of V.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(su->added);
  EXPECT_GT(eig.eigenvalues().minCoeff(), -1e-12 * eig.eigenvalues().maxCoeff());
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(su->covariance(i, i), joint->covariance(i, i));
    std::printf("V_%c: sigma %.3g -> %.3g m/line with the static calibration's uncertainty; from each:", "xyz"[i], joint->stddev(i),
                std::sqrt(su->covariance(i, i)));
    for (size_t j = 0; j < su->parameters.size(); ++j)
      std::printf(" %s %.2g", su->parameters[j].c_str(), std::abs(su->sensitivity(i, static_cast<Eigen::Index>(j))) * sigma[j]);
    std::printf("\n");
  }
  // Without a covariance it says so.
  EXPECT_FALSE(static_uncertainty(rig, ParameterCovariance{}, obs, options, *joint));
}

}  // namespace
}  // namespace lscal

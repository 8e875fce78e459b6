// Verification of a stored calibration against new poses, and differences of two calibrations,
// on seeded simulations of the paper's rig (detections with Gaussian noise as stated). The
// trial tables of docs/method.md (>= 100 trials per row) are `lscal simulate --experiment
// verification`; these are their short versions.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "lscal/calib/estimate/calibrate.h"
#include "lscal/calib/estimate/calibration_diff.h"
#include "lscal/calib/estimate/model_selection.h"
#include "lscal/calib/estimate/rig_parameters.h"
#include "lscal/calib/estimate/verification.h"
#include "lscal/calib/simulate/verification_experiment.h"
#include "support/test_support.h"

namespace lscal {
namespace {

ReferenceCalibration stored(const SimulatedRig& rig, uint64_t seed) {
  auto r = verification_reference(rig, seed);
  EXPECT_TRUE(r) << r.error().message;
  return r ? *r : ReferenceCalibration{};
}

Expected<VerificationResult> verify(const SimulatedRig& rig, const ReferenceCalibration& ref, uint64_t seed) {
  return verify_calibration(verification_poses(rig, seed), ref);
}

TEST(Verification, CleanRigPassesAndTestsAreWellFormed) {
  const SimulatedRig rig = testing::paper_rig_without_distortion();
  int alarms = 0;
  for (uint64_t t = 0; t < 8; ++t) {
    const ReferenceCalibration ref = stored(rig, 100 + t);
    auto v = verify(rig, ref, 500 + t);
    ASSERT_TRUE(v) << v.error().message;
    alarms += v->verdict == Verdict::kRecalibrate;
    EXPECT_NE(v->verdict, Verdict::kCannotTest) << v->summary;
    ASSERT_TRUE(v->residual_test.made);
    ASSERT_TRUE(v->drift_test.made);
    // Three poses: 3 x (6 edges + 2 x markers) residuals minus 3 x 6 pose parameters.
    EXPECT_GT(v->residual_test.dof, 20);
    EXPECT_GE(v->drift_test.dof, 1);
    EXPECT_LE(v->drift_test.dof, static_cast<int>(ref.parameters.names.size()));
    EXPECT_EQ(v->views.size(), 3u);
    // f and v0 are seen by any pose that crosses the sensor.
    EXPECT_NE(std::find(v->testable.begin(), v->testable.end(), "v0"), v->testable.end());
    EXPECT_FALSE(v->moved.has_value() && v->verdict == Verdict::kPass);
  }
  // At the 1 % level 8 clean trials give no alarm with probability 92 %; seeded, so fixed.
  EXPECT_LE(alarms, 1);
}

// The stored noise is an estimate (the reference's residuals, with its redundancy): both tests are
// then F-tests, whose p-values are F(dof, nu)'s and which are more lenient than the chi-square
// tests of the same factors taken as exact, by as much as the redundancy is small.
TEST(Verification, EstimatedStoredNoiseMakesFTests) {
  const SimulatedRig rig = testing::paper_rig_without_distortion();
  const ReferenceCalibration ref = stored(rig, 103);
  ASSERT_GT(ref.edge_redundancy, 0);  // the reference estimated its noise (calibrate's default)
  ASSERT_GT(ref.marker_redundancy, 0);
  ReferenceCalibration exact = ref;
  exact.edge_redundancy = exact.marker_redundancy = 0;
  const CalibrationInput poses = verification_poses(rig, 503);
  auto f = verify_calibration(poses, ref);
  auto c = verify_calibration(poses, exact);
  ASSERT_TRUE(f && c);
  for (const auto* pair : {&f->residual_test, &f->drift_test}) ASSERT_TRUE(pair->made);
  const VerificationTest& fr = f->residual_test;
  const VerificationTest& cr = c->residual_test;
  EXPECT_EQ(cr.denominator_dof, 0.0);
  EXPECT_GT(fr.denominator_dof, std::min(ref.edge_redundancy, ref.marker_redundancy));
  EXPECT_LT(fr.denominator_dof, ref.edge_redundancy + ref.marker_redundancy + 1e-9);
  EXPECT_DOUBLE_EQ(fr.statistic, cr.statistic);  // same whitening, different reference distribution
  EXPECT_NEAR(fr.p_value, f_distribution_survival(fr.statistic / (fr.scale * fr.dof), fr.dof, fr.denominator_dof), 1e-12);
  EXPECT_NEAR(f_distribution_survival(fr.threshold / (fr.scale * fr.dof), fr.dof, fr.denominator_dof), 0.005, 1e-6);
  EXPECT_GT(fr.threshold, cr.threshold);
  EXPECT_GT(f->drift_test.threshold, c->drift_test.threshold);
  EXPECT_EQ(f->drift_test.denominator_dof, std::min(ref.edge_redundancy, ref.marker_redundancy));
  EXPECT_NE(f->summary.find("F-tests"), std::string::npos) << f->summary;

  // The residual statistic mixes the groups: T = X_e s_e + X_m s_m, X_g ~ chi2(k_g) (k_e + k_m = m,
  // the edges' share holding the stored parameters' part), s_g ~ nu_g / chi2(nu_g) each factor's
  // estimation error. Drawn directly, that mix exceeds the threshold with the test's level, 0.5 %.
  // (Referring T / m to F(m, nu) with nu from the raw residual counts, as before, gave 0.79 % of
  // these draws and 1.3 % of the clean simulated trials' residual tests, docs/method.md.)
  ASSERT_GT(fr.edge_dof, 0);
  ASSERT_GT(fr.marker_dof, 0);
  EXPECT_NEAR(fr.edge_dof + fr.marker_dof, fr.dof, 1e-6 * fr.dof);
  {
    std::mt19937_64 rng(7);
    auto chi2 = [&](double k) { return std::gamma_distribution<double>(0.5 * k, 2.0)(rng); };
    const int draws = 400000;
    int above = 0;
    for (int i = 0; i < draws; ++i) {
      const double t = chi2(fr.edge_dof) * ref.edge_redundancy / chi2(ref.edge_redundancy) +
                       chi2(fr.marker_dof) * ref.marker_redundancy / chi2(ref.marker_redundancy);
      above += t > fr.threshold;
    }
    // Binomial sigma at 0.5 %: 1.1e-4.
    EXPECT_NEAR(static_cast<double>(above) / draws, 0.005, 0.0006) << "nu " << fr.denominator_dof << " scale " << fr.scale;
  }
  // A moved principal point is still found by the F-tests.
  SimulatedRig moved = rig;
  moved.line_camera.intrinsics.v0 += 1.0;
  auto m = verify_calibration(verification_poses(moved, 503), ref);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->verdict, Verdict::kRecalibrate) << m->summary;
  ReferenceCalibration bad = ref;
  bad.edge_redundancy = -1;
  auto e = verify_calibration(poses, bad);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("redundanc"), std::string::npos) << e.error().message;
}

TEST(Verification, DetectsAndNamesAMovedPrincipalPoint) {
  const SimulatedRig rig = testing::paper_rig_without_distortion();
  SimulatedRig moved = rig;
  moved.line_camera.intrinsics.v0 += 1.0;
  for (uint64_t t = 0; t < 3; ++t) {
    const ReferenceCalibration ref = stored(rig, 200 + t);
    auto v = verify(moved, ref, 600 + t);
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ(v->verdict, Verdict::kRecalibrate) << v->summary;
    ASSERT_TRUE(v->moved.has_value()) << v->summary;
    const bool names_v0 = *v->moved == "v0" ||
                          std::find(v->also_consistent.begin(), v->also_consistent.end(), "v0") != v->also_consistent.end();
    EXPECT_TRUE(names_v0) << v->summary;
    EXPECT_NE(v->summary.find(" sigma"), std::string::npos) << v->summary;
    if (*v->moved == "v0") {
      const ParameterCheck& c = v->parameters[static_cast<size_t>(ref.parameters.index("v0"))];
      EXPECT_NEAR(c.shift, 1.0, 4 * c.shift_sigma) << v->summary;
    }
  }
}

TEST(Verification, DetectsATenthOfADegreeOfLineFromFrameRotation) {
  const SimulatedRig rig = testing::paper_rig_without_distortion();
  const SimulatedRig rotated = perturbed_rig(rig, RigPerturbation{"rotation", 0.1});
  for (uint64_t t = 0; t < 3; ++t) {
    const ReferenceCalibration ref = stored(rig, 300 + t);
    auto v = verify(rotated, ref, 700 + t);
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ(v->verdict, Verdict::kRecalibrate) << v->summary;
  }
}

TEST(Verification, WithoutTheStoredCovarianceSaysWhatItCannotTest) {
  const SimulatedRig rig = testing::paper_rig_without_distortion();
  ReferenceCalibration ref = stored(rig, 400);
  ref.parameters.valid = false;
  ref.missing_covariance_reason = "rig.yaml has no calibration.covariance";
  auto v = verify(rig, ref, 800);
  ASSERT_TRUE(v) << v.error().message;
  EXPECT_EQ(v->verdict, Verdict::kCannotTest);
  EXPECT_NE(v->summary.find("rig.yaml has no calibration.covariance"), std::string::npos) << v->summary;
  EXPECT_EQ(v->untestable.size(), ref.parameters.names.size());
}

TEST(Verification, RefusesBadOptionsAndUnusablePoses) {
  const SimulatedRig rig = testing::paper_rig_without_distortion();
  const ReferenceCalibration ref = stored(rig, 401);
  VerificationOptions bad;
  bad.alpha = 0.7;
  auto v = verify_calibration(verification_poses(rig, 801), ref, bad);
  ASSERT_FALSE(v);
  EXPECT_NE(v.error().message.find("verify.alpha"), std::string::npos) << v.error().message;
  CalibrationInput no_edges = verification_poses(rig, 802);
  for (auto& view : no_edges.views) view.edges.clear();
  auto w = verify_calibration(no_edges, ref);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("no line-scan edges"), std::string::npos) << w.error().message;
}

TEST(CalibrationDiff, IndependentCalibrationsOfOneRigDoNotDiffer) {
  const SimulatedRig rig = testing::paper_rig_without_distortion();
  int significant = 0;
  for (uint64_t t = 0; t < 8; ++t) {
    auto d = compare_calibrations(stored(rig, 1000 + 2 * t), stored(rig, 1001 + 2 * t));
    ASSERT_TRUE(d) << d.error().message;
    significant += any_significant(*d);
    EXPECT_EQ(d->dof, 8);  // f, v0, r1..r3, t1..t3
    EXPECT_EQ(d->displacement.size(), static_cast<size_t>(kProfileSamples));
  }
  EXPECT_LE(significant, 1);
}

TEST(CalibrationDiff, AMovedPrincipalPointIsSignificantAndMovesTheViewPlanePointByDOverF) {
  const SimulatedRig rig = testing::paper_rig_without_distortion();
  const ReferenceCalibration a = stored(rig, 1100);
  ReferenceCalibration b = a;
  b.camera.intrinsics.v0 += 1.0;  // the same calibration, v0 moved by 1 px: 1 px = D / f on the plane
  DiffOptions o;
  o.working_distance_m = 2.0;
  auto d = compare_calibrations(a, b, o);
  ASSERT_TRUE(d) << d.error().message;
  const ParameterDifference& v0 = d->parameters[static_cast<size_t>(a.parameters.index("v0"))];
  EXPECT_NEAR(v0.difference, 1.0, 1e-9);
  EXPECT_NEAR(v0.sigma, std::sqrt(2.0) * a.parameters.stddev("v0"), 1e-12);
  EXPECT_NEAR(v0.z, 1.0 / v0.sigma, 1e-9);
  // v0 alone off its correlations with line_from_frame is far outside the joint uncertainty.
  EXPECT_TRUE(d->significant) << d->summary;
  const double expected_mm = 1e3 * o.working_distance_m / a.camera.intrinsics.f;  // at the optical axis
  const PlaneDisplacement& centre = d->displacement[d->displacement.size() / 2];
  EXPECT_NEAR(std::abs(centre.along_mm), expected_mm, 0.02 * expected_mm) << d->summary;
  EXPECT_NEAR(centre.across_mm, 0.0, 1e-6);
  EXPECT_NE(d->summary.find("v0"), std::string::npos) << d->summary;
}

// Each calibration's covariance carries its estimated noise (with its redundancy): the tests are
// F-tests, as verify's. For b = a shifted, both shares are equal and Satterthwaite gives twice the
// smaller group redundancy; the statistic is the same as the chi-square test's, the threshold higher.
TEST(CalibrationDiff, EstimatedNoiseMakesFTests) {
  const SimulatedRig rig = testing::paper_rig_without_distortion();
  const ReferenceCalibration a = stored(rig, 1100);
  ASSERT_GT(a.edge_redundancy, 0);
  ASSERT_GT(a.marker_redundancy, 0);
  ReferenceCalibration b = a;
  b.camera.intrinsics.v0 += 0.3 * a.parameters.stddev("v0");
  ReferenceCalibration a0 = a, b0 = b;
  a0.edge_redundancy = a0.marker_redundancy = b0.edge_redundancy = b0.marker_redundancy = 0;
  auto f = compare_calibrations(a, b);
  auto c = compare_calibrations(a0, b0);
  ASSERT_TRUE(f && c);
  const double nu = 2.0 * std::min(a.edge_redundancy, a.marker_redundancy);
  EXPECT_NEAR(f->denominator_dof, nu, 1e-9 * nu);
  EXPECT_EQ(c->denominator_dof, 0.0);
  EXPECT_DOUBLE_EQ(f->statistic, c->statistic);
  EXPECT_NEAR(f->p_value, f_distribution_survival(f->statistic / f->dof, f->dof, nu), 1e-12);
  EXPECT_NEAR(f_distribution_survival(f->threshold / f->dof, f->dof, nu), 0.01, 1e-6);
  EXPECT_GT(f->threshold, c->threshold);
  EXPECT_GT(f->p_value, c->p_value);
  const ParameterDifference& v0 = f->parameters[static_cast<size_t>(a.parameters.index("v0"))];
  EXPECT_NEAR(v0.denominator_dof, nu, 1e-9 * nu);
  EXPECT_NEAR(v0.p_value, f_distribution_survival(v0.z * v0.z, 1, nu), 1e-12);
  EXPECT_NE(f->summary.find("F("), std::string::npos) << f->summary;
  // One side exact: only the other's redundancy counts, weighted by its share (half): 4 x nu_min.
  b.edge_redundancy = b.marker_redundancy = 0;
  auto h = compare_calibrations(a, b);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->denominator_dof, 2.0 * nu, 1e-9 * nu);
}

TEST(CalibrationDiff, NeedsBothCovariances) {
  const SimulatedRig rig = testing::paper_rig_without_distortion();
  const ReferenceCalibration a = stored(rig, 1200);
  ReferenceCalibration b = a;
  b.parameters.valid = false;
  auto d = compare_calibrations(a, b);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("the second calibration has no covariance"), std::string::npos) << d.error().message;
}

// The docs' trial table in short: the paper's rig (k estimated), every perturbation of the issue.
TEST(VerificationTrials, ShortRunOfTheDocumentedTable) {
  auto rows = run_verification_trials(paper_rig(), standard_perturbations(), 4, 1);
  ASSERT_TRUE(rows) << rows.error().message;
  ASSERT_EQ(rows->size(), standard_perturbations().size() + 1);
  for (const auto& r : *rows) {
    EXPECT_EQ(r.trials, 4) << r.perturbation;
    EXPECT_EQ(r.failures, 0) << r.perturbation;
  }
  EXPECT_LE(rows->front().positives, 1) << "false alarms on the clean rig";
  for (size_t i = 1; i + 1 < rows->size(); ++i) {
    const VerificationTrialRow& r = (*rows)[i];
    const bool strong = r.perturbation.find("0.01") == std::string::npos && r.perturbation.find("f ") != 0;
    if (strong) {
      EXPECT_EQ(r.positives, 4) << r.perturbation;
    }
  }
  EXPECT_LE(rows->back().positives, 1) << "two calibrations of one rig differ";
  EXPECT_NE(to_csv(rows->front()).find("\"none (clean)\",4,0,"), std::string::npos) << to_csv(rows->front());
}

// The rendered table's short version (docs/method.md: `lscal simulate --experiment verification
// --rendered --issue-set`): one clean trial on rendered and measured images. The stored calibration
// carries its estimated noise and redundancy, so verify makes F-tests, and the clean rig passes.
TEST(VerificationTrials, RenderedCleanTrialPassesWithFTests) {
  VerificationTrialOptions o;
  o.rendered = true;
  o.diff = false;
  auto ref = verification_reference(paper_rig(), 7, o);
  ASSERT_TRUE(ref) << ref.error().message;
  EXPECT_GT(ref->edge_redundancy, 10);
  EXPECT_GT(ref->marker_redundancy, 10);
  auto v = verify_calibration(verification_poses(paper_rig(), 17, o), *ref);
  ASSERT_TRUE(v) << v.error().message;
  EXPECT_GT(v->residual_test.denominator_dof, 0);
  EXPECT_EQ(v->verdict, Verdict::kPass) << v->summary;
}

TEST(RigParameters, NamesReadAndWriteTheCameraAndTheirUnits) {
  SimulatedRig rig = paper_rig();
  EXPECT_EQ(rig_parameter_unit("f"), "px");
  EXPECT_EQ(rig_parameter_unit("r2"), "rad");
  EXPECT_EQ(rig_parameter_unit("t3"), "m");
  EXPECT_EQ(rig_parameter_unit("frame.cx"), "px");
  EXPECT_EQ(rig_parameter_unit("frame.k1"), "1");
  EXPECT_EQ(rig_parameter_unit("focal"), "");
  LineScanCamera cam = rig.line_camera;
  FrameCamera frame = rig.frame_camera;
  ASSERT_TRUE(set_rig_parameter("t2", 0.25, &cam, &frame));
  EXPECT_DOUBLE_EQ(*rig_parameter("t2", cam, frame), 0.25);
  Eigen::VectorXd r(3);
  r << 0.01, -0.02, 0.03;
  ASSERT_TRUE(set_rig_parameters({"r1", "r2", "r3"}, r, &cam, &frame));
  EXPECT_NEAR(*rig_parameter("r2", cam, frame), -0.02, 1e-15);
  auto unknown = rig_parameter("focal", cam, frame);
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("unknown parameter 'focal'"), std::string::npos);
  EXPECT_EQ(parameter_amount_text(0.001, "m", true), "+1 mm");
  EXPECT_EQ(parameter_amount_text(M_PI / 180, "rad"), "1 deg");
}

}  // namespace
}  // namespace lscal

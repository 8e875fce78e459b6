// On-site verification: do a few new poses still agree with a stored calibration and its
// covariance, or has the rig moved (transport, a knock) so that it must be recalibrated?
//
// The new poses' pattern poses are nuisance parameters, estimated; the stored parameters theta_s
// (line intrinsics, distortion, line_from_frame, a refined frame camera) carry their covariance
// Sigma_s. With the residuals whitened by the new observations' noise (their stated noise times the
// stored calibration's variance factors per group), J_theta and J_pose their Jacobians at theta_s
// and Q an orthonormal basis of the residual space the poses leave (Q^T J_pose = 0):
//
// 1. Residual test: z = Q^T r at theta_s and the fitted poses has covariance
//    C = I + A Sigma_s A^T (A = Q^T J_theta) under H0, so T = z^T C^-1 z ~ chi2(n - rank J_pose).
// 2. Drift test: the new poses' information about theta (poses marginalised) is A^T A. Generalised
//    eigenvectors W (W^T Sigma_s^-1 W = I, W^T A^T A W = diag(lambda)) diagonalise both; lambda_k
//    is the share of the stored information that the new poses add along direction k. On the
//    directions with lambda_k >= min_information_ratio (the subspace the poses observe) the
//    re-estimate a_k of theta - theta_s (Gauss-Newton on the new poses alone, poses refitted) has
//    variance 1/lambda_k from the new data and 1 from the stored calibration, so
//    M = sum_k a_k^2 / (1 + 1/lambda_k) ~ chi2(K).
// The stored noise variance factors are estimates (the stored calibration's residuals, with its
// redundancy nu per group): the true noise is the stored one times an unknown c with
// nu / c ~ chi2(nu), which scales both statistics. So when the redundancy is stored, T / m and
// M / K are referred to F(m, nu) and F(K, nu') instead of chi2 / dof (nu: the groups'
// redundancies combined by Satterthwaite, weighted by the new poses' residual counts; nu': the
// smallest group redundancy, as the drift is seen through the edges alone). A rig file without
// it (factors exact, e.g. the stated noise trusted) keeps the chi-square tests.
// The verdict is "recalibrate" when either test rejects at alpha / 2 (Bonferroni: at most alpha
// together). A detected drift is attributed to the single parameter whose shift explains the most
// of the residuals (generalised least squares with C), reported with its combined sigma.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/core/limits.h"
#include "lscal/calib/estimate/calibration_result.h"
#include "lscal/calib/model/observations.h"

namespace lscal {

struct VerificationOptions {
  double alpha = 0.01;  // level of the verdict (false alarms on an unchanged rig); each test at alpha / 2
  // Directions (and single parameters) along which the new poses carry less than this share of
  // the stored calibration's information are not tested: a test there has no power.
  double min_information_ratio = 0.3;
  int max_iterations = 5;  // Gauss-Newton steps of the re-estimate
  static constexpr Limits kAlphaLimits = Limits::above(0, 0.5);
  static constexpr Limits kMinInformationRatioLimits = Limits::above(0, 1);
  Status check() const;
};

// What a verification tests against: a stored calibration with its covariance.
struct ReferenceCalibration {
  LineScanCamera camera;
  FrameCamera frame_camera;
  // Names, units, values and covariance of every calibrated parameter (rig_parameters.h names);
  // covariance.valid == false when the rig file has none (an old one): nothing can be tested.
  ParameterCovariance parameters;
  // The stored calibration's estimated noise per group (estimated / stated variance), applied to
  // the new poses' stated noise.
  double edge_variance_factor = 1.0;
  double marker_variance_factor = 1.0;
  // The redundancy (degrees of freedom) each factor was estimated with; 0: the factor is exact
  // (the stated noise, trusted).
  double edge_redundancy = 0.0;
  double marker_redundancy = 0.0;
  std::string missing_covariance_reason;  // why parameters.valid is false, for the user
};

struct VerificationTest {
  std::string name;        // "residuals" or "drift"
  double statistic = 0.0;  // chi-square
  int dof = 0;
  // > 0: F-test, statistic / (scale dof) against F(dof, denominator_dof) (the stored noise is
  // estimated); 0: chi-square test of statistic / scale.
  double denominator_dof = 0.0;
  // 1 but for the residual test with estimated noise: its groups' mix, moment-matched.
  double scale = 1.0;
  // Residual test: the share of dof whose noise the edges' and the markers' stored factor scale (the
  // stored parameters' part with the smaller redundancy's group); they sum to dof. 0 otherwise.
  double edge_dof = 0.0, marker_dof = 0.0;
  double p_value = 1.0;
  double threshold = 0.0;  // statistic above this rejects (level alpha / 2)
  bool rejected = false;
  bool made = false;       // false: not enough redundancy or nothing observable
};

struct ParameterCheck {
  std::string name, unit;
  double stored = 0.0, stored_sigma = 0.0;
  // The shift of this parameter alone that explains the new poses best, with its sigma (new
  // noise and stored covariance together) and its significance shift / shift_sigma.
  double shift = 0.0, shift_sigma = 0.0, z = 0.0;
  double information_ratio = 0.0;  // (stored sigma / shift sigma)^2: what the new poses add
  // The single-parameter drift detected with 80 % power at the verdict's level, two-sided.
  double detectable_shift = 0.0;
  bool testable = false;           // information_ratio >= min_information_ratio
  double reestimated = 0.0;        // stored + the drift test's re-estimate (observable subspace)
};

struct VerifiedView {
  std::string id;
  int residuals = 0;
  double chi2 = 0.0;  // whitened sum of squares under the stored parameters, its pose fitted
  double edge_rms_px = 0.0, marker_rms_px = 0.0;
};

struct SkippedView {
  std::string id;
  std::string reason;
};

enum class Verdict { kPass, kRecalibrate, kCannotTest };
const char* to_string(Verdict verdict);

struct VerificationResult {
  Verdict verdict = Verdict::kCannotTest;
  double alpha = 0.01;
  VerificationTest residual_test;
  VerificationTest drift_test;
  std::vector<ParameterCheck> parameters;  // stored order
  std::vector<std::string> testable, untestable;
  std::optional<std::string> moved;  // the parameter the drift is attributed to
  std::vector<std::string> also_consistent;  // other parameters that explain it nearly as well
  std::vector<VerifiedView> views;
  std::vector<SkippedView> skipped;
  std::string summary;  // one plain-language paragraph
};

// `poses` are the new observations (pattern, frame camera and line sensor as in the session).
// Fails only on bad input or when no pose is usable; a reference without covariance gives verdict
// kCannotTest with the residuals and the reason.
Expected<VerificationResult> verify_calibration(const CalibrationInput& poses, const ReferenceCalibration& reference,
                                                const VerificationOptions& options = {});

}  // namespace lscal

// The difference of two calibrations of one rig (e.g. before and after transport), with the
// uncertainty of both: each parameter's difference against the combined sigma
// sqrt(sigma_a^2 + sigma_b^2) (the calibrations are independent), a joint test of all differences
// against Sigma_a + Sigma_b, and what the difference means on the object: the displacement of
// the point each sensor pixel sees on a working plane at a stated distance (view_plane_accuracy.h),
// in mm, with its sigma.
//
// Levels: the joint test (chi-square with one degree of freedom per parameter) at alpha; each
// parameter's two-sided test at alpha / (number of parameters) (Bonferroni), so that "some
// parameter differs significantly" also has probability at most alpha for two calibrations of an
// unchanged rig.
//
// Each covariance was computed with the noise its own calibration estimated (variance factors per
// group, with their redundancy: ReferenceCalibration.edge_redundancy / marker_redundancy), so it is
// uncertain by a scale c with nu / c ~ chi2(nu) (verification.h). When the redundancy is stored the
// tests are F-tests, as verify's: a calibration's covariance takes its smallest group redundancy
// (conservative), and the two combine by Satterthwaite with the share each contributes (per
// parameter sigma_a^2 and sigma_b^2; jointly tr(S^-1 Sigma_a) and tr(S^-1 Sigma_b), S = Sigma_a +
// Sigma_b): z^2 against F(1, nu_i), the joint statistic / n against F(n, nu). Without a stored
// redundancy (factors exact) the chi-square tests remain.
#pragma once

#include <string>
#include <vector>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/core/limits.h"
#include "lscal/calib/estimate/verification.h"
#include "lscal/calib/estimate/view_plane_accuracy.h"

namespace lscal {

struct DiffOptions {
  double alpha = 0.01;
  double working_distance_m = 1.0;
  int samples = kProfileSamples;  // sensor positions of the displacement profile
  static constexpr Limits kAlphaLimits = Limits::above(0, 0.5);
  Status check() const;
};

struct ParameterDifference {
  std::string name, unit;
  double a = 0.0, b = 0.0;              // a parameter one calibration does not estimate is its fixed value there, sigma 0
  double sigma_a = 0.0, sigma_b = 0.0;
  double difference = 0.0;              // b - a
  double sigma = 0.0;                   // sqrt(sigma_a^2 + sigma_b^2)
  double z = 0.0;
  double p_value = 1.0;                 // two-sided
  bool significant = false;             // at alpha / number of parameters
  double denominator_dof = 0.0;         // > 0: z^2 against F(1, denominator_dof); 0: chi-square
};

struct PlaneDisplacement {
  double v_px = 0.0;
  double along_mm = 0.0, across_mm = 0.0;  // where b's pixel looks minus where a's does
  double sigma_along_mm = 0.0, sigma_across_mm = 0.0;
};

struct CalibrationDifference {
  std::vector<ParameterDifference> parameters;  // a's order, then b's extra parameters
  double statistic = 0.0;  // d^T (Sigma_a + Sigma_b)^-1 d
  int dof = 0;
  double p_value = 1.0;
  double threshold = 0.0;  // of the statistic (for an F-test: dof times the F quantile)
  double denominator_dof = 0.0;  // > 0: statistic / dof against F(dof, denominator_dof); 0: chi-square
  bool significant = false;
  double alpha = 0.01;
  double working_distance_m = 1.0;
  std::vector<PlaneDisplacement> displacement;
  PlaneDisplacement largest_across, largest_along;  // the samples of largest |displacement|
  std::string summary;
};

// What `lscal diff` answers with its exit code: the joint test or any parameter's significant.
bool any_significant(const CalibrationDifference& d);

// Both calibrations need their covariance (parameters.valid).
Expected<CalibrationDifference> compare_calibrations(const ReferenceCalibration& a, const ReferenceCalibration& b,
                                                     const DiffOptions& options = {});

}  // namespace lscal

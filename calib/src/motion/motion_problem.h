// Private: the one Ceres problem of the motion estimators (joint MLE, its covariance and the CRLB).
#pragma once

#include <array>
#include <vector>

#include <ceres/problem.h>
#include <ceres/solver.h>
#include <Eigen/Core>

#include "lscal/calib/estimate/calibration_result.h"
#include "lscal/calib/model/scan_model.h"
#include "lscal/calib/motion/motion_calibration.h"
#include "lscal/calib/motion/scan_observations.h"

namespace lscal::detail {

class MotionProblem {
 public:
  // The observation groups of `options` (use_scan_points, use_edge_points, use_frames) at `initial`;
  // the line intrinsics are free with options.refine_line_intrinsics.
  MotionProblem(const CalibrationState& rig, const ScanObservations& obs, const MotionOptions& options,
                const ScanGeometry& initial);
  MotionProblem(const MotionProblem&) = delete;
  MotionProblem& operator=(const MotionProblem&) = delete;

  ceres::Solver::Summary solve(int max_iterations);
  ScanGeometry geometry() const;
  int num_parameters() const;  // reported tangent parameters (MotionCalibration order)
  int num_residuals() const { return problem_.NumResiduals(); }
  // (J^T J)^-1 of the whitened problem over the reported parameters; false when rank deficient.
  bool covariance(Eigen::MatrixXd* C);
  // The whitened residuals and their Jacobian over the reported parameters (either may be null).
  bool evaluate(Eigen::VectorXd* residuals, Eigen::MatrixXd* J);
  // The parameter names and units, MotionCalibration order.
  void describe(std::vector<std::string>* names, std::vector<std::string>* units) const;

 private:
  const CalibrationState& rig_;
  MotionOptions options_;
  LineScanIntrinsics intrinsics_;
  std::array<double, 2> f_v0_{};
  std::array<double, 4> k_{};
  std::array<double, 3> r_{}, t_{}, v_{};
  bool k_free_ = false;
  ceres::Problem problem_;
};

// Predictions and whitened chi2 of every observation at `g` (no solver).
void motion_residuals(const CalibrationState& rig, const ScanObservations& obs, const MotionOptions& options,
                      const ScanGeometry& g, MotionResiduals* out, double* chi2);

}  // namespace lscal::detail

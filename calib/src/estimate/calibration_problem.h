// Private: the Ceres problem shared by every estimator (MLE, the paper's LM, CRLB, covariance).
#pragma once

#include <array>
#include <optional>
#include <vector>

#include <ceres/problem.h>
#include <ceres/solver.h>

#include "lscal/calib/estimate/calibration_result.h"
#include "lscal/calib/estimate/mle_refinement.h"
#include "lscal/calib/model/observations.h"

namespace lscal::detail {

struct ProblemConfig {
  LineDistortion distortion = LineDistortion::kNone;
  VarianceFactors noise;           // each group's stated variance times its factor
  bool estimate_poses = true;      // false: pattern poses frozen (the paper)
  bool use_markers = true;         // frame-image marker residuals (the paper: none)
  bool unit_edge_weights = false;  // the paper's eq. 31 is unweighted
  bool refine_frame = false;
  // Which frame-camera parameters refine_frame frees; unset: the prior's non-zero sigmas, else fx..p2.
  std::optional<std::array<bool, FrameCamera::kNumParams>> frame_free;
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale = 3.0;
};

class CalibrationProblem {
 public:
  CalibrationProblem(const CalibrationInput& input, const CalibrationState& initial, const ProblemConfig& config);
  CalibrationProblem(const CalibrationProblem&) = delete;
  CalibrationProblem& operator=(const CalibrationProblem&) = delete;

  ceres::Problem& problem() { return problem_; }
  // Solves, and writes the outcome into `result`: success (a usable solution that converged),
  // termination, iterations, initial and final cost. The summary is returned for the rest.
  ceres::Solver::Summary solve(const ceres::Solver::Options& options, CalibrationResult* result);
  CalibrationState state() const;
  // Names, units and current values of the reported parameters (no covariance).
  ParameterCovariance describe() const;
  // The reported parameter blocks, in ParameterCovariance order.
  std::vector<const double*> covariance_blocks() const;
  int num_tangent_parameters() const;
  // Holds the reported blocks constant (e.g. to fit only the pattern poses), or frees them again.
  void set_reported_constant(bool constant);
  // The whitened residuals and their dense Jacobian at the current parameters: columns are the
  // reported blocks' tangent parameters (ParameterCovariance order) followed by every other free
  // block's (the pattern poses in view order, 3 rotation + 3 translation each, then the targets').
  bool jacobian(Eigen::MatrixXd* J, Eigen::VectorXd* residuals);
  // The observation group of each row of jacobian(): 0 edges, 1 markers, 2 targets, 3 other.
  std::vector<int> jacobian_row_groups() const;

  // Computes the covariance of the reported parameters into `out` (out->valid says if it worked).
  void compute_covariance(ParameterCovariance* out);

  // Per observation group at the current parameters, whitened with the current factors: residual
  // count, sum of squares and redundancy (count minus the trace of the group's block of the hat
  // matrix J (J^T J)^+ J^T), the ingredients of variance-component estimation. False when the
  // Jacobian cannot be evaluated.
  struct GroupSums {
    int count = 0;
    double sum_squares = 0.0;
    double redundancy = 0.0;
  };
  bool group_sums(GroupSums* edges, GroupSums* markers, GroupSums* targets);
  // Just the sums of squares (edges, markers, targets), without the Jacobian.
  std::array<double, 3> group_squares();

 private:
  const CalibrationInput& input_;
  ProblemConfig config_;
  std::array<bool, FrameCamera::kNumParams> frame_free_{};
  std::array<double, 2> intrinsics_{};
  std::array<double, 4> k_{};
  std::array<double, 3> r_{};
  std::array<double, 3> t_{};
  FrameCamera frame_;
  std::vector<std::array<double, 4>> pose_q_;
  std::vector<std::array<double, 3>> pose_t_;
  std::vector<std::array<double, 4>> target_q_;
  std::vector<std::array<double, 3>> target_t_;
  std::vector<ceres::ResidualBlockId> edge_blocks_, marker_blocks_, target_blocks_, other_blocks_;
  ceres::Problem problem_;

  // Dense Jacobian (rows: residuals of `rows` in order; columns: free tangent parameters, the
  // reported blocks first) and the residuals; false when it cannot be evaluated.
  bool dense_jacobian(const std::vector<ceres::ResidualBlockId>& rows, Eigen::MatrixXd* J, Eigen::VectorXd* residuals);
};

// Residuals of every view at `state`, in pixels, plus the whitened chi2.
void compute_residuals(const CalibrationInput& input, const CalibrationState& state, CalibrationResult* result);

ResidualSummary summarise(const std::vector<double>& abs_values);

// Square-root information U (U^T U = covariance^-1) of a 2x2 covariance.
Eigen::Matrix2d sqrt_information(const Eigen::Matrix2d& covariance);

}  // namespace lscal::detail

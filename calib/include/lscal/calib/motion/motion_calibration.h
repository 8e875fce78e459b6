// Motion calibration (issue 13; docs/method.md, "Scans of moving targets"): the velocity V of a
// target relative to the rig (metres per line, line frame) and its pose at line 0, from a scan and
// the frame images at its trigger lines, given the rig's static calibration.
//
// Three estimators:
//   closed_form_motion            Draréni's linear method (with Donné's normalisation) from scans of a
//                                 planar chessboard alone; the initial value of the others.
//   calibrate_motion_frames_only  Hui et al. [51]: the target pose at every trigger through the static
//                                 calibration (frame camera + line_from_frame), V by weighted least
//                                 squares of the trigger translations against their lines.
//   calibrate_motion_joint        joint maximum likelihood of V, the pose at line 0 and optionally the
//                                 line-scan intrinsics, from the scan's corners and/or edges and the
//                                 frame points: one whitened Ceres problem gives the estimate, its
//                                 covariance and its Cramér–Rao bound.
//
// The static calibration is a CalibrationState (estimate/calibration_result.h): its camera (line
// intrinsics, line_from_frame) and frame_camera; its pattern poses are not used. It is held fixed:
// the covariances here are conditional on it; static_uncertainty adds its own uncertainty.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/estimate/calibration_result.h"
#include "lscal/calib/model/scan_model.h"
#include "lscal/calib/motion/scan_observations.h"

namespace lscal {

struct MotionOptions {
  bool refine_line_intrinsics = false;  // joint: also estimate f, v0 and the model's free k
  double scan_sigma_px = 0.1;           // scan corners: per coordinate (u in lines, v in pixels)
  double edge_sigma_px = 0.1;           // scan edge points: v
  double frame_sigma_px = 0.2;          // frame points: per coordinate
  // The target must not rotate during the scan: the rotation fitted across the triggers' poses
  // (their rotation rate times the lines they span) above this by more than 3 sigma of that fit is
  // an error.
  double max_rotation_deg = 0.05;
  bool use_scan_points = true;  // joint: which observation groups enter the problem
  bool use_edge_points = true;
  bool use_frames = true;
  int min_scan_points = 6;  // closed form: per scan of the board (the DLT's 11 unknowns need 6)
  int min_frame_points = 4;  // per trigger frame
  int max_iterations = 100;
  bool compute_covariance = true;

  Status check() const;
};

// Per-observation residuals (predicted - observed) at the estimate, in pixels (u in lines).
struct MotionResiduals {
  std::vector<Eigen::Vector2d> scan;                 // one per scan point
  std::vector<double> edges;                         // one per edge point
  std::vector<std::vector<Eigen::Vector2d>> frames;  // per trigger, per point
  double scan_rms = 0.0;                             // per coordinate
  double edge_rms = 0.0;
  double frame_rms = 0.0;  // per coordinate
};

struct MotionCalibration {
  std::string estimator;  // "closed-form", "frames-only", "joint"
  bool success = false;
  std::string message;  // what happened, for a person
  ScanGeometry geometry;
  // Parameter order: velocity (3, m/line), rotation vector of line_from_target at line 0 (3, rad),
  // its translation (3, m), then f, v0 (px) and the free k when refined.
  std::vector<std::string> parameter_names;  // "V_x" "V_y" "V_z" "r1" "r2" "r3" "t1" "t2" "t3" ["f" "v0" "k1" ..]
  std::vector<std::string> parameter_units;
  Eigen::VectorXd parameters;
  Eigen::MatrixXd covariance;  // of this estimator, with the stated noise; empty when not computed
  // The Cramér–Rao bound of the joint problem on the data this estimator used, at the estimate
  // (the joint estimator's covariance is its bound; the frames-only one's may exceed it).
  Eigen::MatrixXd crlb;
  MotionResiduals residuals;
  double chi2 = 0.0;  // whitened by the stated noise (joint; frames-only: its least squares)
  int degrees_of_freedom = 0;
  std::string termination;  // the solver's
  int iterations = 0;
  double scan_rotation_deg = 0.0;  // the rotation fitted across the triggers (0 without frames)

  // Standard deviation of parameter `i` (NaN without covariance).
  double stddev(int i) const;
};

// The parameter vector of `g` in MotionCalibration order (velocity, rotation vector, translation,
// and with `with_intrinsics` f, v0 and the free k).
Eigen::VectorXd motion_parameters(const ScanGeometry& g, bool with_intrinsics);

// Hui et al. [51]. Needs >= 2 trigger frames with >= options.min_frame_points points each. Errors:
// too few frames or points, a frame pose that cannot be found, a rotation during the scan above
// options.max_rotation_deg, a motion inside the view plane (scan_model.h).
Expected<MotionCalibration> calibrate_motion_frames_only(const CalibrationState& rig, const ScanObservations& obs,
                                                         const MotionOptions& options);

// Joint maximum likelihood, started from `initial`.
Expected<MotionCalibration> calibrate_motion_joint(const CalibrationState& rig, const ScanObservations& obs,
                                                   const MotionOptions& options, const ScanGeometry& initial);
// ... started from the frames-only estimate when there are >= 2 frames, else from the closed form
// of the scan points (which then must be a chessboard scan).
Expected<MotionCalibration> calibrate_motion_joint(const CalibrationState& rig, const ScanObservations& obs,
                                                   const MotionOptions& options);

// What a user runs (lscal calibrate-motion, the rendered scan experiment): the frames-only estimate
// when there are >= 2 trigger frames, then the joint one started from it (else from the closed
// form). With `estimate_noise` the noise of each observation group is then set to the joint fit's
// residual RMS and both estimators run again from the joint estimate, so their covariances carry
// the noise the data show rather than the stated guess of MotionOptions (a detector's error on a
// real scan is not known in advance; docs/method.md, "Rendered scans").
struct MotionEstimates {
  std::optional<MotionCalibration> frames_only;  // absent with fewer than 2 trigger frames
  MotionCalibration joint;
  MotionOptions options;        // with the noise both were computed with
  bool noise_estimated = false;
};
Expected<MotionEstimates> calibrate_motion(const CalibrationState& rig, const ScanObservations& obs,
                                           const MotionOptions& options, bool estimate_noise = true);

// The Cramér–Rao bound of the joint problem at `truth` for the observations' design (which points,
// which edges, which frames at which lines; their measured values are not used), in
// MotionCalibration's parameter order.
Expected<Eigen::MatrixXd> motion_crlb(const CalibrationState& rig, const ScanGeometry& truth,
                                      const ScanObservations& design, const MotionOptions& options);

// The static calibration's own uncertainty in a joint estimate (first order; docs/method.md, "Scans
// of moving targets"). The joint estimate theta minimises the whitened residuals r(theta, s) at the
// static calibration s (f, v0, the free k, line_from_frame, the frame camera's parameters: the
// names of rig_parameters.h); an error ds of s moves it by A ds, A = -(J^T J)^-1 J^T J_s with J_s =
// dr/ds at the estimate (central differences). With the static covariance S:
//   covariance = joint.covariance + A S A^T.
// The static parameters the joint estimate refined itself (f, v0, k with refine_line_intrinsics)
// and those without a sigma in S are left out.
struct StaticUncertainty {
  std::vector<std::string> parameters;  // the static parameters propagated (columns of A)
  Eigen::MatrixXd sensitivity;          // A: d(joint parameters) / d(static parameters)
  Eigen::MatrixXd added;                // A S A^T
  Eigen::MatrixXd covariance;           // joint.covariance + added (MotionCalibration order)
};
Expected<StaticUncertainty> static_uncertainty(const CalibrationState& rig, const ParameterCovariance& static_covariance,
                                               const ScanObservations& obs, const MotionOptions& options,
                                               const MotionCalibration& joint);

// Draréni's linear method from scans of a planar board (chessboard corners in the scan), with the
// line-scan intrinsics known. Per scan, u is affine and s = d^-1((v - v0) / f) is a 1-D homography
// of the target coordinates, so [u, s, 1] ~ H [X, Y, 1, X^2, Y^2, XY] (the review's eq. 29) with 11
// unknowns, found by a DLT. The pose and V follow from the orthonormality of the rotation's first
// two columns:
//   - one scan gives 8 numbers for 9 unknowns (pose 6, V 3): a one-parameter family. With one scan
//     the method assumes Draréni's motion, perpendicular to the sensor and the optical axis
//     (V = (V_x, 0, 0)); a real V_y, V_z then biases the pose (the joint estimate removes it);
//   - >= 2 scans of the board at different orientations sharing V (one transport, one speed) give
//     8n numbers for 6n + 3 unknowns: the general V, from the same equations solved by Gauss-Newton
//     from the one-scan solutions.
// Extracting u's affine map from H: Draréni divides by H's r31, r32 entries, which vanish for a
// board nearly parallel to the image plane (the degeneracy of the review's Sec. 6.2); Donné's
// normalisation divides H by h33 (lambda t_z, never 0 for a board in front of the camera).
// The scan alone cannot tell a board moving +X from its mirror image in the view plane moving -X:
// the solution has V_x > 0 (or < 0 with vx_sign = -1).
struct ClosedFormMotionOptions {
  bool donne_normalisation = true;
  int vx_sign = +1;
  int min_points = 6;
};
// One ScanGeometry per scan (the board's pose at line 0 of that scan), all with the same V.
Expected<std::vector<ScanGeometry>> closed_form_motion_scans(const LineScanIntrinsics& intrinsics,
                                                             const std::vector<std::vector<ScanPoint>>& scans,
                                                             const ClosedFormMotionOptions& options);
// The first scan's geometry.
Expected<ScanGeometry> closed_form_motion(const LineScanIntrinsics& intrinsics,
                                          const std::vector<std::vector<ScanPoint>>& scans_of_planar_board,
                                          bool donne_normalisation);

}  // namespace lscal

// Ceres cost functors of the motion estimators (motion_calibration.h), in the manner of
// estimate/cost_functions.h: residuals whitened by their standard deviation, so a sum of squares
// is a chi-square and (J^T J)^-1 the covariance. Their create() are defined in
// motion_cost_functions.cc, the one unit that instantiates their autodiff (as estimate/cost_functions.h).
//
// Parameter blocks:
//   line_intrinsics [f, v0]   line_distortion [k0, k1, k2, k3]   (as in estimate/cost_functions.h)
//   line_from_target at line 0: rotation vector [3] (rad), translation [3] (m)
//   velocity V [3] (m per line, line frame)
#pragma once

#include <array>

#include <ceres/cost_function.h>
#include <ceres/rotation.h>
#include <Eigen/Core>

#include "lscal/calib/core/rigid.h"
#include "lscal/calib/model/frame_camera.h"
#include "lscal/calib/model/line_camera.h"
#include "lscal/calib/model/scan_model.h"

namespace lscal {

// A chessboard corner in the scan: (u_pred - u_obs, v_pred - v_obs) / sigma.
struct ScanPointResidual {
  ScanPointResidual(const Eigen::Vector2d& target, const Eigen::Vector2d& scan, double sigma)
      : target_(target), scan_(scan), inv_sigma_(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* f_v0, const T* k, const T* r, const T* t, const T* velocity, T* residual) const {
    const T xy[2] = {T(target_.x()), T(target_.y())};
    T uv[2];
    project_scan_point(f_v0, k, r, t, velocity, xy, uv);
    residual[0] = (uv[0] - T(scan_.x())) * T(inv_sigma_);
    residual[1] = (uv[1] - T(scan_.y())) * T(inv_sigma_);
    return true;
  }

  static ceres::CostFunction* create(const Eigen::Vector2d& target, const Eigen::Vector2d& scan, double sigma);

 private:
  Eigen::Vector2d target_;
  Eigen::Vector2d scan_;
  double inv_sigma_;
};

// The sensor coordinate at which scan row `line` sees the target's feature line a X + b Y + c = 0:
// the view plane cuts the target (at its pose of that line) in a line, which meets the feature line
// in one point (the static method's cut, estimate/cost_functions.h predict_edge).
template <typename T>
T predict_scan_edge(double line, const Eigen::Vector3d& target_line, const T* f_v0, const T* k, const T* r,
                    const T* t, const T* velocity) {
  T R[9];
  ceres::AngleAxisToRotationMatrix(r, ceres::RowMajorAdapter3x3(R));
  const T tx = t[0] + T(line) * velocity[0];
  const T ty = t[1] + T(line) * velocity[1];
  const T tz = t[2] + T(line) * velocity[2];
  // View plane X_line = 0 on the target (Z = 0): R00 X + R01 Y + tx = 0.
  const T a = T(target_line[0]), b = T(target_line[1]), c = T(target_line[2]);
  const T hx = R[1] * c - tx * b;
  const T hy = tx * a - R[0] * c;
  const T hw = R[0] * b - R[1] * a;
  const T X = hx / hw, Y = hy / hw;
  const T Yl = R[3] * X + R[4] * Y + ty;
  const T Zl = R[6] * X + R[7] * Y + tz;
  return project_line_point(f_v0[0], f_v0[1], k, Yl, Zl);
}

// An edge of lscal's pattern in a scan row: (v_pred - v_obs) / sigma.
struct ScanEdgeResidual {
  ScanEdgeResidual(double line, double v, const Eigen::Vector3d& target_line, double sigma)
      : line_(line), v_(v), target_line_(target_line), inv_sigma_(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* f_v0, const T* k, const T* r, const T* t, const T* velocity, T* residual) const {
    residual[0] = (predict_scan_edge(line_, target_line_, f_v0, k, r, t, velocity) - T(v_)) * T(inv_sigma_);
    return true;
  }

  static ceres::CostFunction* create(double line, double v, const Eigen::Vector3d& target_line, double sigma);

 private:
  double line_;
  double v_;
  Eigen::Vector3d target_line_;
  double inv_sigma_;
};

// A target point in the frame image taken at trigger line `line`: the target at its pose of that
// line, through the fixed static calibration (frame_from_line = line_from_frame^-1, frame camera):
// (pixel_pred - pixel_obs) / sigma.
struct TriggerFrameResidual {
  TriggerFrameResidual(double line, const Eigen::Vector2d& target, const Eigen::Vector2d& pixel, double sigma,
                       const Rigid3d& frame_from_line, const FrameCamera& frame)
      : line_(line), target_(target), pixel_(pixel), inv_sigma_(1.0 / sigma),
        R_fl_(frame_from_line.rotation_matrix()), t_fl_(frame_from_line.translation), frame_(frame.params) {}

  template <typename T>
  bool operator()(const T* r, const T* t, const T* velocity, T* residual) const {
    const T q[3] = {T(target_.x()), T(target_.y()), T(0)};
    T p[3];
    ceres::AngleAxisRotatePoint(r, q, p);
    Eigen::Matrix<T, 3, 1> pl;
    for (int i = 0; i < 3; ++i) pl[i] = p[i] + t[i] + T(line_) * velocity[i];
    const Eigen::Matrix<T, 3, 1> pf = R_fl_.cast<T>() * pl + t_fl_.cast<T>();
    T px[2];
    project_frame_point(frame_.data(), pf.data(), px);
    residual[0] = (px[0] - T(pixel_.x())) * T(inv_sigma_);
    residual[1] = (px[1] - T(pixel_.y())) * T(inv_sigma_);
    return true;
  }

  static ceres::CostFunction* create(double line, const Eigen::Vector2d& target, const Eigen::Vector2d& pixel,
                                     double sigma, const Rigid3d& frame_from_line, const FrameCamera& frame);

 private:
  double line_;
  Eigen::Vector2d target_;
  Eigen::Vector2d pixel_;
  double inv_sigma_;
  Eigen::Matrix3d R_fl_;
  Eigen::Vector3d t_fl_;
  std::array<double, FrameCamera::kNumParams> frame_;
};

}  // namespace lscal

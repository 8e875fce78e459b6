// Ceres cost functors. Residuals are whitened (divided by their standard deviation), so a sum of
// squares is a chi-square and the Ceres covariance is the parameter covariance.
//
// The functors' create() are defined in cost_functions.cc, the one unit that instantiates their
// autodiff evaluation (see calib/CMakeLists.txt for why it matters under ASan).
//
// Parameter blocks (shared by every estimator):
//   line_intrinsics [f, v0]           line_distortion [k0, k1, k2, k3]
//   line_from_frame rotation vector r [3] (Rodrigues, as the paper's r1 r2 r3), translation t [3]
//   frame_from_pattern quaternion [x y z w] (Eigen order, on EigenQuaternionManifold), translation [3]
//   frame intrinsics [fx fy cx cy k1 k2 p1 p2 k3 k4 k5 k6]
#pragma once

#include <array>

#include <ceres/cost_function.h>
#include <ceres/rotation.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lscal/calib/model/frame_camera.h"
#include "lscal/calib/model/line_camera.h"

namespace lscal {

// The sensor coordinate at which the line-scan camera sees feature line `line` (a X + b Y + c = 0
// on the pattern) for given intrinsics, rig and pattern pose. The intersection point is recomputed
// from the current extrinsics (the paper's Sec. 3.4.1), so the residual is an exact function of all
// parameters.
template <typename T>
T predict_edge(const Eigen::Vector3d& line, const T* intrinsics, const T* k, const T* r_lf, const T* t_lf,
               const T* q_fp, const T* t_fp) {
  T R_lf[9];
  ceres::AngleAxisToRotationMatrix(r_lf, ceres::RowMajorAdapter3x3(R_lf));
  const Eigen::Map<const Eigen::Quaternion<T>> q(q_fp);
  const Eigen::Matrix<T, 3, 3> R_fp = q.toRotationMatrix();
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> tfp(t_fp);
  // View plane X_line = 0 in frame coordinates: n_f . x + t_lf[0] = 0, n_f = first row of R_lf.
  const Eigen::Matrix<T, 3, 1> n_f(R_lf[0], R_lf[1], R_lf[2]);
  // ... and in pattern coordinates, restricted to Z = 0: (n_p.x) X + (n_p.y) Y + d = 0.
  const Eigen::Matrix<T, 3, 1> n_p = R_fp.transpose() * n_f;
  const T d = n_f.dot(tfp) + t_lf[0];
  // Intersection with the feature line (cross product of homogeneous lines).
  const T a = T(line[0]), b = T(line[1]), c = T(line[2]);
  const T hx = n_p[1] * c - d * b;
  const T hy = d * a - n_p[0] * c;
  const T hw = n_p[0] * b - n_p[1] * a;
  const Eigen::Matrix<T, 3, 1> P(hx / hw, hy / hw, T(0));
  const Eigen::Matrix<T, 3, 1> Pf = R_fp * P + tfp;
  const T Y = R_lf[3] * Pf[0] + R_lf[4] * Pf[1] + R_lf[5] * Pf[2] + t_lf[1];
  const T Z = R_lf[6] * Pf[0] + R_lf[7] * Pf[1] + R_lf[8] * Pf[2] + t_lf[2];
  return project_line_point(intrinsics[0], intrinsics[1], k, Y, Z);
}

// Line-scan edge residual (v_pred - v_obs) / sigma.
struct LineEdgeResidual {
  LineEdgeResidual(const Eigen::Vector3d& feature_line, double v, double sigma)
      : line_(feature_line), v_(v), inv_sigma_(1.0 / sigma) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* k, const T* r_lf, const T* t_lf, const T* q_fp, const T* t_fp,
                  T* residual) const {
    residual[0] = (predict_edge(line_, intrinsics, k, r_lf, t_lf, q_fp, t_fp) - T(v_)) * T(inv_sigma_);
    return true;
  }

  static ceres::CostFunction* create(const Eigen::Vector3d& feature_line, double v, double sigma);

 private:
  Eigen::Vector3d line_;
  double v_;
  double inv_sigma_;
};

// Frame-camera reprojection residual of a known target point, whitened by the observation's
// square-root information matrix U (U^T U = covariance^-1).
struct FrameReprojectionResidual {
  FrameReprojectionResidual(const Eigen::Vector3d& point, const Eigen::Vector2d& pixel,
                            const Eigen::Matrix2d& sqrt_information)
      : point_(point), pixel_(pixel), U_(sqrt_information) {}

  template <typename T>
  bool operator()(const T* frame_params, const T* q_fp, const T* t_fp, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_fp);
    const Eigen::Matrix<T, 3, 1> p = q * point_.cast<T>() + Eigen::Map<const Eigen::Matrix<T, 3, 1>>(t_fp);
    T px[2];
    project_frame_point(frame_params, p.data(), px);
    const T ex = px[0] - T(pixel_.x());
    const T ey = px[1] - T(pixel_.y());
    residual[0] = T(U_(0, 0)) * ex + T(U_(0, 1)) * ey;
    residual[1] = T(U_(1, 0)) * ex + T(U_(1, 1)) * ey;
    return true;
  }

  static ceres::CostFunction* create(const Eigen::Vector3d& point, const Eigen::Vector2d& pixel,
                                     const Eigen::Matrix2d& sqrt_information);

 private:
  Eigen::Vector3d point_;
  Eigen::Vector2d pixel_;
  Eigen::Matrix2d U_;
};

// Gaussian prior on the frame camera's parameters; entries with sigma = 0 contribute nothing
// (those parameters are held constant by the problem's manifold).
struct FramePriorResidual {
  using Params = std::array<double, FrameCamera::kNumParams>;
  FramePriorResidual(const Params& mean, const Params& sigma) : mean_(mean), sigma_(sigma) {}

  template <typename T>
  bool operator()(const T* frame_params, T* residual) const {
    for (int i = 0; i < FrameCamera::kNumParams; ++i)
      residual[i] = sigma_[i] > 0 ? (frame_params[i] - T(mean_[i])) / T(sigma_[i]) : T(0);
    return true;
  }

  static ceres::CostFunction* create(const Params& mean, const Params& sigma);

 private:
  Params mean_;
  Params sigma_;
};

}  // namespace lscal

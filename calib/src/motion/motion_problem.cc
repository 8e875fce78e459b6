#include "motion/motion_problem.h"

#include <cmath>

#include <ceres/manifold.h>
#include <Eigen/Eigenvalues>

#include "lscal/calib/motion/motion_cost_functions.h"

namespace lscal::detail {

MotionProblem::MotionProblem(const CalibrationState& rig, const ScanObservations& obs, const MotionOptions& options,
                             const ScanGeometry& initial)
    : rig_(rig), options_(options), intrinsics_(initial.intrinsics) {
  f_v0_ = {initial.intrinsics.f, initial.intrinsics.v0};
  k_ = initial.intrinsics.k;
  const Eigen::Vector3d r = initial.line_from_target.rotation_vector();
  for (int i = 0; i < 3; ++i) {
    r_[i] = r[i];
    t_[i] = initial.line_from_target.translation[i];
    v_[i] = initial.velocity[i];
  }
  if (options.use_scan_points) {
    for (const ScanPoint& p : obs.scan_points)
      problem_.AddResidualBlock(ScanPointResidual::create(p.target, p.scan, options.scan_sigma_px), nullptr,
                                f_v0_.data(), k_.data(), r_.data(), t_.data(), v_.data());
  }
  if (options.use_edge_points) {
    for (const ScanEdgePoint& e : obs.edge_points)
      problem_.AddResidualBlock(ScanEdgeResidual::create(e.line, e.v, e.target_line, options.edge_sigma_px), nullptr,
                                f_v0_.data(), k_.data(), r_.data(), t_.data(), v_.data());
  }
  if (options.use_frames) {
    const Rigid3d frame_from_line = rig.camera.line_from_frame.inverse();
    for (const TriggerFrame& f : obs.frames)
      for (const FramePoint& p : f.points)
        problem_.AddResidualBlock(TriggerFrameResidual::create(f.line, p.target, p.pixel, options.frame_sigma_px,
                                                               frame_from_line, rig.frame_camera),
                                  nullptr, r_.data(), t_.data(), v_.data());
  }
  const auto free = free_coefficients(intrinsics_.distortion);
  k_free_ = options.refine_line_intrinsics && num_free_coefficients(intrinsics_.distortion) > 0;
  if (problem_.HasParameterBlock(f_v0_.data())) {
    if (!options.refine_line_intrinsics) problem_.SetParameterBlockConstant(f_v0_.data());
    if (!k_free_) {
      problem_.SetParameterBlockConstant(k_.data());
    } else if (num_free_coefficients(intrinsics_.distortion) < 4) {
      std::vector<int> fixed;
      for (int i = 0; i < 4; ++i)
        if (!free[i]) fixed.push_back(i);
      problem_.SetManifold(k_.data(), new ceres::SubsetManifold(4, fixed));
    }
  }
}

ceres::Solver::Summary MotionProblem::solve(int max_iterations) {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = max_iterations;
  o.function_tolerance = 1e-14;
  o.gradient_tolerance = 1e-14;
  o.parameter_tolerance = 1e-14;
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem_, &summary);
  return summary;
}

ScanGeometry MotionProblem::geometry() const {
  ScanGeometry g;
  g.intrinsics = intrinsics_;
  g.intrinsics.f = f_v0_[0];
  g.intrinsics.v0 = f_v0_[1];
  g.intrinsics.k = k_;
  g.line_from_target = Rigid3d::from_rotation_vector(Eigen::Vector3d(r_[0], r_[1], r_[2]),
                                                     Eigen::Vector3d(t_[0], t_[1], t_[2]));
  g.velocity = Eigen::Vector3d(v_[0], v_[1], v_[2]);
  return g;
}

int MotionProblem::num_parameters() const {
  int n = 9;
  if (options_.refine_line_intrinsics && problem_.HasParameterBlock(f_v0_.data())) {
    n += 2;
    if (k_free_) n += num_free_coefficients(intrinsics_.distortion);
  }
  return n;
}

void MotionProblem::describe(std::vector<std::string>* names, std::vector<std::string>* units) const {
  *names = {"V_x", "V_y", "V_z", "r1", "r2", "r3", "t1", "t2", "t3"};
  *units = {"m/line", "m/line", "m/line", "rad", "rad", "rad", "m", "m", "m"};
  if (num_parameters() > 9) {
    names->push_back("f");
    names->push_back("v0");
    units->push_back("px");
    units->push_back("px");
    const auto free = free_coefficients(intrinsics_.distortion);
    if (k_free_)
      for (int i = 0; i < 4; ++i)
        if (free[i]) {
          names->push_back(coefficient_name(intrinsics_.distortion, i));
          units->push_back("1");
        }
  }
}

bool MotionProblem::evaluate(Eigen::VectorXd* residuals, Eigen::MatrixXd* J) {
  std::vector<double*> blocks = {v_.data(), r_.data(), t_.data()};
  if (num_parameters() > 9) {
    blocks.push_back(f_v0_.data());
    if (k_free_) blocks.push_back(k_.data());
  }
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  ceres::CRSMatrix crs;
  std::vector<double> r;
  if (!problem_.Evaluate(eo, nullptr, residuals ? &r : nullptr, nullptr, J ? &crs : nullptr)) return false;
  if (residuals) *residuals = Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
  if (J) {
    *J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
    for (int row = 0; row < crs.num_rows; ++row)
      for (int i = crs.rows[row]; i < crs.rows[row + 1]; ++i) (*J)(row, crs.cols[i]) = crs.values[i];
  }
  return true;
}

bool MotionProblem::covariance(Eigen::MatrixXd* C) {
  Eigen::MatrixXd J;
  if (!evaluate(nullptr, &J)) return false;
  // Columns scaled to unit norm (V in m/line and f in px differ by 10 orders of magnitude).
  const Eigen::VectorXd scale = J.colwise().norm().transpose();
  if (J.cols() != num_parameters() || (scale.array() <= 0).any()) return false;
  const Eigen::MatrixXd Js = J * scale.cwiseInverse().asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Js.transpose() * Js);
  const Eigen::VectorXd ev = eig.eigenvalues();
  if (!(ev.minCoeff() > 1e-13 * ev.maxCoeff())) return false;
  const Eigen::MatrixXd Cs = eig.eigenvectors() * ev.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
  const Eigen::VectorXd inv = scale.cwiseInverse();
  *C = inv.asDiagonal() * Cs * inv.asDiagonal();
  return C->allFinite();
}

void motion_residuals(const CalibrationState& rig, const ScanObservations& obs, const MotionOptions& options,
                      const ScanGeometry& g, MotionResiduals* out, double* chi2) {
  *out = MotionResiduals{};
  double c2 = 0.0;
  const double fv0[2] = {g.intrinsics.f, g.intrinsics.v0};
  const Eigen::Vector3d r = g.line_from_target.rotation_vector();
  const Eigen::Vector3d& t = g.line_from_target.translation;
  const double* k = g.intrinsics.k.data();
  double ss = 0.0;
  for (const ScanPoint& p : obs.scan_points) {
    const double xy[2] = {p.target.x(), p.target.y()};
    double uv[2];
    project_scan_point(fv0, k, r.data(), t.data(), g.velocity.data(), xy, uv);
    const Eigen::Vector2d e(uv[0] - p.scan.x(), uv[1] - p.scan.y());
    out->scan.push_back(e);
    ss += e.squaredNorm();
    if (options.use_scan_points) c2 += e.squaredNorm() / (options.scan_sigma_px * options.scan_sigma_px);
  }
  if (!obs.scan_points.empty()) out->scan_rms = std::sqrt(ss / (2.0 * static_cast<double>(obs.scan_points.size())));
  ss = 0.0;
  for (const ScanEdgePoint& e : obs.edge_points) {
    const double d = predict_scan_edge(e.line, e.target_line, fv0, k, r.data(), t.data(), g.velocity.data()) - e.v;
    out->edges.push_back(d);
    ss += d * d;
    if (options.use_edge_points) c2 += d * d / (options.edge_sigma_px * options.edge_sigma_px);
  }
  if (!obs.edge_points.empty()) out->edge_rms = std::sqrt(ss / static_cast<double>(obs.edge_points.size()));
  ss = 0.0;
  int n = 0;
  const Rigid3d frame_from_line = rig.camera.line_from_frame.inverse();
  for (const TriggerFrame& f : obs.frames) {
    std::vector<Eigen::Vector2d> res;
    const Rigid3d pose = frame_from_line * g.line_from_target_at(f.line);
    for (const FramePoint& p : f.points) {
      const Eigen::Vector2d e = rig.frame_camera.project(pose * Eigen::Vector3d(p.target.x(), p.target.y(), 0)) - p.pixel;
      res.push_back(e);
      ss += e.squaredNorm();
      ++n;
      if (options.use_frames) c2 += e.squaredNorm() / (options.frame_sigma_px * options.frame_sigma_px);
    }
    out->frames.push_back(std::move(res));
  }
  if (n > 0) out->frame_rms = std::sqrt(ss / (2.0 * n));
  *chi2 = c2;
}

}  // namespace lscal::detail

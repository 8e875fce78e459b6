#include "estimate/calibration_problem.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <ceres/crs_matrix.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "lscal/calib/estimate/cost_functions.h"
#include "lscal/calib/estimate/rig_parameters.h"

namespace lscal::detail {

namespace {

ceres::LossFunction* make_loss(RobustLoss loss, double scale) {
  switch (loss) {
    case RobustLoss::kNone: return nullptr;
    case RobustLoss::kHuber: return new ceres::HuberLoss(scale);
    case RobustLoss::kCauchy: return new ceres::CauchyLoss(scale);
  }
  return nullptr;
}

std::array<double, 4> quaternion_of(const Rigid3d& T) {
  const Eigen::Vector4d c = T.rotation.normalized().coeffs();
  return {c[0], c[1], c[2], c[3]};
}

Rigid3d rigid_of(const std::array<double, 4>& q, const std::array<double, 3>& t) {
  return {Eigen::Quaterniond(q[3], q[0], q[1], q[2]), Eigen::Vector3d(t[0], t[1], t[2])};
}

}  // namespace

Eigen::Matrix2d sqrt_information(const Eigen::Matrix2d& covariance) {
  const Eigen::Matrix2d info = covariance.inverse();
  const Eigen::LLT<Eigen::Matrix2d> llt(info);
  return llt.matrixU();
}

CalibrationProblem::CalibrationProblem(const CalibrationInput& input, const CalibrationState& initial,
                                       const ProblemConfig& config)
    : input_(input), config_(config), frame_(initial.frame_camera) {
  const LineScanIntrinsics& in = initial.camera.intrinsics;
  intrinsics_ = {in.f, in.v0};
  const auto free_k = free_coefficients(config.distortion);
  for (int i = 0; i < 4; ++i) k_[i] = free_k[i] ? in.k[i] : 0.0;
  const Eigen::Vector3d r = initial.camera.line_from_frame.rotation_vector();
  const Eigen::Vector3d t = initial.camera.line_from_frame.translation;
  r_ = {r[0], r[1], r[2]};
  t_ = {t[0], t[1], t[2]};
  for (const Rigid3d& T : initial.frame_from_pattern) {
    pose_q_.push_back(quaternion_of(T));
    pose_t_.push_back({T.translation[0], T.translation[1], T.translation[2]});
  }
  for (const Rigid3d& T : initial.frame_from_target) {
    target_q_.push_back(quaternion_of(T));
    target_t_.push_back({T.translation[0], T.translation[1], T.translation[2]});
  }
  assert(pose_q_.size() == input.views.size());
  assert(target_q_.size() == input.frame_calibration_views.size());

  if (config.refine_frame) {
    if (config.frame_free) {
      frame_free_ = *config.frame_free;
    } else if (input.frame_prior) {
      for (int i = 0; i < FrameCamera::kNumParams; ++i) frame_free_[i] = input.frame_prior->sigma[i] > 0;
    } else {
      for (int i = 0; i <= FrameCamera::kP2; ++i) frame_free_[i] = true;
    }
  }

  // Parameter blocks and their manifolds.
  problem_.AddParameterBlock(intrinsics_.data(), 2);
  problem_.AddParameterBlock(k_.data(), 4);
  if (num_free_coefficients(config.distortion) == 0) {
    problem_.SetParameterBlockConstant(k_.data());
  } else if (num_free_coefficients(config.distortion) < 4) {
    std::vector<int> fixed;
    for (int i = 0; i < 4; ++i)
      if (!free_k[i]) fixed.push_back(i);
    problem_.SetManifold(k_.data(), new ceres::SubsetManifold(4, fixed));
  }
  problem_.AddParameterBlock(r_.data(), 3);
  problem_.AddParameterBlock(t_.data(), 3);
  problem_.AddParameterBlock(frame_.params.data(), FrameCamera::kNumParams);
  const int num_frame_free = static_cast<int>(std::count(frame_free_.begin(), frame_free_.end(), true));
  if (num_frame_free == 0) {
    problem_.SetParameterBlockConstant(frame_.params.data());
  } else if (num_frame_free < FrameCamera::kNumParams) {
    std::vector<int> fixed;
    for (int i = 0; i < FrameCamera::kNumParams; ++i)
      if (!frame_free_[i]) fixed.push_back(i);
    problem_.SetManifold(frame_.params.data(), new ceres::SubsetManifold(FrameCamera::kNumParams, fixed));
  }
  for (size_t j = 0; j < pose_q_.size(); ++j) {
    problem_.AddParameterBlock(pose_q_[j].data(), 4, new ceres::EigenQuaternionManifold());
    problem_.AddParameterBlock(pose_t_[j].data(), 3);
    if (!config.estimate_poses) {
      problem_.SetParameterBlockConstant(pose_q_[j].data());
      problem_.SetParameterBlockConstant(pose_t_[j].data());
    }
  }

  // Residuals, each group whitened by its stated noise times its variance factor.
  const double edge_scale = std::sqrt(config.noise.edges), marker_scale = std::sqrt(config.noise.markers),
               target_scale = std::sqrt(config.noise.targets);
  for (size_t j = 0; j < input.views.size(); ++j) {
    const ViewObservations& view = input.views[j];
    for (const EdgeObservation& e : view.edges) {
      const double sigma = (config.unit_edge_weights ? 1.0 : e.sigma) * edge_scale;
      edge_blocks_.push_back(problem_.AddResidualBlock(LineEdgeResidual::create(input.pattern.feature_line(e.line), e.v, sigma),
                                                       make_loss(config.loss, config.loss_scale), intrinsics_.data(), k_.data(),
                                                       r_.data(), t_.data(), pose_q_[j].data(), pose_t_[j].data()));
    }
    if (!config.use_markers) continue;
    for (const MarkerObservation& m : view.markers) {
      const PatternMarker* pm = input.pattern.find_marker(m.id);
      assert(pm);
      marker_blocks_.push_back(problem_.AddResidualBlock(
          FrameReprojectionResidual::create(Eigen::Vector3d(pm->centre.x(), pm->centre.y(), 0.0), m.pixel,
                                            sqrt_information(m.covariance) / marker_scale),
          make_loss(config.loss, config.loss_scale), frame_.params.data(), pose_q_[j].data(), pose_t_[j].data()));
    }
  }
  for (size_t j = 0; j < input.frame_calibration_views.size(); ++j) {
    const FrameCalibrationView& fv = input.frame_calibration_views[j];
    problem_.AddParameterBlock(target_q_[j].data(), 4, new ceres::EigenQuaternionManifold());
    problem_.AddParameterBlock(target_t_[j].data(), 3);
    const Eigen::Matrix2d U = Eigen::Matrix2d::Identity() / (fv.sigma * target_scale);
    for (size_t i = 0; i < fv.pixels.size(); ++i) {
      target_blocks_.push_back(problem_.AddResidualBlock(FrameReprojectionResidual::create(fv.object_points[i], fv.pixels[i], U),
                                                         make_loss(config.loss, config.loss_scale), frame_.params.data(),
                                                         target_q_[j].data(), target_t_[j].data()));
    }
  }
  if (config.refine_frame && input.frame_prior) {
    std::array<double, FrameCamera::kNumParams> mean = input.frame_camera.params;
    other_blocks_.push_back(
        problem_.AddResidualBlock(FramePriorResidual::create(mean, input.frame_prior->sigma), nullptr, frame_.params.data()));
  }
}

ceres::Solver::Summary CalibrationProblem::solve(const ceres::Solver::Options& options, CalibrationResult* result) {
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem_, &summary);
  result->success = summary.IsSolutionUsable() && summary.termination_type != ceres::NO_CONVERGENCE;
  result->termination = summary.message;
  result->iterations = static_cast<int>(summary.iterations.size());
  result->initial_cost = summary.initial_cost;
  result->final_cost = summary.final_cost;
  return summary;
}

CalibrationState CalibrationProblem::state() const {
  CalibrationState s;
  s.camera.intrinsics.f = intrinsics_[0];
  s.camera.intrinsics.v0 = intrinsics_[1];
  s.camera.intrinsics.distortion = config_.distortion;
  s.camera.intrinsics.k = k_;
  s.camera.intrinsics.sensor_pixels = input_.line_sensor_pixels;
  s.camera.line_from_frame = Rigid3d::from_rotation_vector(Eigen::Vector3d(r_[0], r_[1], r_[2]),
                                                           Eigen::Vector3d(t_[0], t_[1], t_[2]));
  s.frame_camera = frame_;
  for (size_t j = 0; j < pose_q_.size(); ++j) s.frame_from_pattern.push_back(rigid_of(pose_q_[j], pose_t_[j]));
  for (size_t j = 0; j < target_q_.size(); ++j) s.frame_from_target.push_back(rigid_of(target_q_[j], target_t_[j]));
  return s;
}

ParameterCovariance CalibrationProblem::describe() const {
  ParameterCovariance p;
  std::vector<double> values;
  auto add = [&](const std::string& name, const std::string& unit, double value) {
    p.names.push_back(name);
    p.units.push_back(unit);
    values.push_back(value);
  };
  add("f", "px", intrinsics_[0]);
  add("v0", "px", intrinsics_[1]);
  const auto free_k = free_coefficients(config_.distortion);
  for (int i = 0; i < 4; ++i)
    if (free_k[i]) add(coefficient_name(config_.distortion, i), "1", k_[i]);
  add("r1", "rad", r_[0]);
  add("r2", "rad", r_[1]);
  add("r3", "rad", r_[2]);
  add("t1", "m", t_[0]);
  add("t2", "m", t_[1]);
  add("t3", "m", t_[2]);
  for (int i = 0; i < FrameCamera::kNumParams; ++i)
    if (frame_free_[i]) add(std::string("frame.") + frame_parameter_name(i), i < 4 ? "px" : "1", frame_.params[i]);
  p.values = Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
  return p;
}

std::vector<const double*> CalibrationProblem::covariance_blocks() const {
  std::vector<const double*> blocks = {intrinsics_.data()};
  if (num_free_coefficients(config_.distortion) > 0) blocks.push_back(k_.data());
  blocks.push_back(r_.data());
  blocks.push_back(t_.data());
  if (std::count(frame_free_.begin(), frame_free_.end(), true) > 0) blocks.push_back(frame_.params.data());
  return blocks;
}

int CalibrationProblem::num_tangent_parameters() const {
  std::vector<double*> blocks;
  problem_.GetParameterBlocks(&blocks);
  int n = 0;
  for (double* b : blocks)
    if (!problem_.IsParameterBlockConstant(b)) n += problem_.ParameterBlockTangentSize(b);
  return n;
}

void CalibrationProblem::set_reported_constant(bool constant) {
  for (const double* b : covariance_blocks()) {
    if (constant) problem_.SetParameterBlockConstant(b);
    else problem_.SetParameterBlockVariable(const_cast<double*>(b));
  }
}

bool CalibrationProblem::jacobian(Eigen::MatrixXd* J, Eigen::VectorXd* residuals) {
  std::vector<ceres::ResidualBlockId> rows;
  problem_.GetResidualBlocks(&rows);
  return dense_jacobian(rows, J, residuals);
}

std::vector<int> CalibrationProblem::jacobian_row_groups() const {
  std::vector<ceres::ResidualBlockId> rows;
  problem_.GetResidualBlocks(&rows);
  const std::array<const std::vector<ceres::ResidualBlockId>*, 3> groups = {&edge_blocks_, &marker_blocks_, &target_blocks_};
  std::vector<int> out;
  for (ceres::ResidualBlockId id : rows) {
    int g = 3;
    for (int k = 0; k < 3 && g == 3; ++k)
      if (std::find(groups[static_cast<size_t>(k)]->begin(), groups[static_cast<size_t>(k)]->end(), id) !=
          groups[static_cast<size_t>(k)]->end())
        g = k;
    out.insert(out.end(), static_cast<size_t>(problem_.GetCostFunctionForResidualBlock(id)->num_residuals()), g);
  }
  return out;
}

bool CalibrationProblem::dense_jacobian(const std::vector<ceres::ResidualBlockId>& rows, Eigen::MatrixXd* J,
                                        Eigen::VectorXd* residuals) {
  const std::vector<const double*> reported = covariance_blocks();
  std::vector<double*> blocks;
  for (const double* b : covariance_blocks()) blocks.push_back(const_cast<double*>(b));
  std::vector<double*> all;
  problem_.GetParameterBlocks(&all);
  for (double* b : all) {
    if (problem_.IsParameterBlockConstant(b)) continue;
    if (std::find(blocks.begin(), blocks.end(), b) == blocks.end()) blocks.push_back(b);
  }
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  eo.residual_blocks = rows;
  std::vector<double> res;
  ceres::CRSMatrix crs;
  if (!problem_.Evaluate(eo, nullptr, residuals ? &res : nullptr, nullptr, &crs)) return false;
  *J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int i = crs.rows[r]; i < crs.rows[r + 1]; ++i) (*J)(r, crs.cols[i]) = crs.values[i];
  if (residuals) *residuals = Eigen::Map<const Eigen::VectorXd>(res.data(), static_cast<Eigen::Index>(res.size()));
  return true;
}

void CalibrationProblem::compute_covariance(ParameterCovariance* out) {
  // Covariance = (J^T J)^-1 in the tangent space of all free blocks (residuals are whitened), then
  // the reported blocks' part of it, which marginalises over the pattern poses. Columns are scaled
  // to unit norm first: f (pixels) and k (dimensionless, weakly observed) differ by many orders of
  // magnitude, which makes the unscaled normal matrix look singular when it is not.
  *out = describe();
  out->valid = false;
  std::vector<ceres::ResidualBlockId> rows;
  problem_.GetResidualBlocks(&rows);
  Eigen::MatrixXd J;
  if (!dense_jacobian(rows, &J, nullptr)) return;
  const Eigen::VectorXd scale = J.colwise().norm().transpose();
  if ((scale.array() <= 0).any()) return;  // a parameter no residual depends on
  const Eigen::MatrixXd Js = J * scale.cwiseInverse().asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Js.transpose() * Js);
  const Eigen::VectorXd ev = eig.eigenvalues();
  if (!(ev.minCoeff() > 1e-14 * ev.maxCoeff())) return;  // rank deficient: not determined
  const Eigen::MatrixXd Cs = eig.eigenvectors() * ev.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
  const Eigen::Index n = out->values.size();
  const Eigen::VectorXd inv = scale.head(n).cwiseInverse();
  out->covariance = inv.asDiagonal() * Cs.topLeftCorner(n, n) * inv.asDiagonal();
  out->valid = out->covariance.allFinite();
}

bool CalibrationProblem::group_sums(GroupSums* edges, GroupSums* markers, GroupSums* targets) {
  std::vector<ceres::ResidualBlockId> rows = edge_blocks_;
  rows.insert(rows.end(), marker_blocks_.begin(), marker_blocks_.end());
  rows.insert(rows.end(), target_blocks_.begin(), target_blocks_.end());
  rows.insert(rows.end(), other_blocks_.begin(), other_blocks_.end());
  Eigen::MatrixXd J;
  Eigen::VectorXd res;
  if (!dense_jacobian(rows, &J, &res)) return false;
  // Diagonal of the hat matrix through the scaled, pseudo-inverted normal matrix: h_i = |E^T js_i|^2 / l.
  Eigen::VectorXd scale = J.colwise().norm().transpose();
  for (Eigen::Index i = 0; i < scale.size(); ++i)
    if (!(scale[i] > 0)) scale[i] = 1.0;
  const Eigen::MatrixXd Js = J * scale.cwiseInverse().asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Js.transpose() * Js);
  const Eigen::VectorXd ev = eig.eigenvalues();
  const double floor = 1e-12 * ev.maxCoeff();
  Eigen::VectorXd inv_sqrt(ev.size());
  for (Eigen::Index i = 0; i < ev.size(); ++i) inv_sqrt[i] = ev[i] > floor ? 1.0 / std::sqrt(ev[i]) : 0.0;
  const Eigen::MatrixXd P = Js * eig.eigenvectors() * inv_sqrt.asDiagonal();  // rows: J_i E / sqrt(l)
  const Eigen::VectorXd h = P.rowwise().squaredNorm();
  Eigen::Index row = 0;
  auto accumulate = [&](const std::vector<ceres::ResidualBlockId>& blocks, int size, GroupSums* g) {
    *g = GroupSums{};
    for (size_t b = 0; b < blocks.size(); ++b)
      for (int k = 0; k < size; ++k, ++row) {
        ++g->count;
        g->sum_squares += res[row] * res[row];
        g->redundancy += 1.0 - h[row];
      }
  };
  accumulate(edge_blocks_, 1, edges);
  accumulate(marker_blocks_, 2, markers);
  accumulate(target_blocks_, 2, targets);
  return true;
}

std::array<double, 3> CalibrationProblem::group_squares() {
  std::array<double, 3> out{};
  const std::vector<ceres::ResidualBlockId>* groups[3] = {&edge_blocks_, &marker_blocks_, &target_blocks_};
  for (int g = 0; g < 3; ++g) {
    if (groups[g]->empty()) continue;
    ceres::Problem::EvaluateOptions eo;
    eo.residual_blocks = *groups[g];
    eo.apply_loss_function = false;
    double cost = 0.0;
    if (problem_.Evaluate(eo, &cost, nullptr, nullptr, nullptr)) out[static_cast<size_t>(g)] = 2.0 * cost;
  }
  return out;
}

ResidualSummary summarise(const std::vector<double>& abs_values) {
  ResidualSummary s;
  s.count = static_cast<int>(abs_values.size());
  if (abs_values.empty()) return s;
  double ss = 0.0;
  for (double a : abs_values) {
    ss += a * a;
    s.max_abs = std::max(s.max_abs, a);
  }
  s.rms = std::sqrt(ss / abs_values.size());
  std::vector<double> sorted = abs_values;
  std::sort(sorted.begin(), sorted.end());
  const size_t m = sorted.size() / 2;
  s.median_abs = sorted.size() % 2 ? sorted[m] : 0.5 * (sorted[m - 1] + sorted[m]);
  return s;
}

void compute_residuals(const CalibrationInput& input, const CalibrationState& state, CalibrationResult* result) {
  result->views.clear();
  result->chi2 = 0.0;
  std::vector<double> all_edges, all_markers;
  const Eigen::Vector3d r = state.camera.line_from_frame.rotation_vector();
  const Eigen::Vector3d t = state.camera.line_from_frame.translation;
  const double intr[2] = {state.camera.intrinsics.f, state.camera.intrinsics.v0};
  for (size_t j = 0; j < input.views.size(); ++j) {
    const ViewObservations& view = input.views[j];
    ViewResiduals vr;
    vr.view_id = view.id;
    const Rigid3d& T = state.frame_from_pattern[j];
    const auto q = quaternion_of(T);
    double edge_ss = 0.0, marker_ss = 0.0;
    for (const EdgeObservation& e : view.edges) {
      const double pred = predict_edge(input.pattern.feature_line(e.line), intr, state.camera.intrinsics.k.data(),
                                       r.data(), t.data(), q.data(), T.translation.data());
      const double res = pred - e.v;
      vr.edge_lines.push_back(e.line);
      vr.edge_v.push_back(e.v);
      vr.edge_px.push_back(res);
      edge_ss += res * res;
      vr.chi2 += (res / e.sigma) * (res / e.sigma);
      all_edges.push_back(std::abs(res));
    }
    for (const MarkerObservation& m : view.markers) {
      const PatternMarker* pm = input.pattern.find_marker(m.id);
      if (!pm) continue;
      const Eigen::Vector2d pred = state.frame_camera.project(T * Eigen::Vector3d(pm->centre.x(), pm->centre.y(), 0));
      const Eigen::Vector2d res = pred - m.pixel;
      vr.marker_ids.push_back(m.id);
      vr.marker_px.push_back(res);
      marker_ss += res.squaredNorm();
      vr.chi2 += res.dot(m.covariance.inverse() * res);
      all_markers.push_back(std::abs(res.x()));
      all_markers.push_back(std::abs(res.y()));
    }
    vr.edge_rms = view.edges.empty() ? 0.0 : std::sqrt(edge_ss / view.edges.size());
    vr.marker_rms = view.markers.empty() ? 0.0 : std::sqrt(marker_ss / (2.0 * view.markers.size()));
    result->chi2 += vr.chi2;
    result->views.push_back(std::move(vr));
  }
  result->edges = summarise(all_edges);
  result->markers = summarise(all_markers);
}

}  // namespace lscal::detail

#include "lscal/calib/motion/motion_calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <ceres/problem.h>
#include <ceres/solver.h>
#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/strprintf.h"
#include "lscal/calib/estimate/rig_parameters.h"
#include "lscal/calib/motion/motion_cost_functions.h"
#include "motion/motion_problem.h"

namespace lscal {
namespace {

using detail::strprintf;
constexpr double kDeg = 180.0 / M_PI;

// The target pose in the line frame at one trigger, with its covariance (rotation vector, translation).
struct TriggerPose {
  double line = 0;
  Eigen::Vector3d r, t;
  Eigen::Matrix<double, 6, 6> covariance;
};

Expected<TriggerPose> trigger_pose(const CalibrationState& rig, const TriggerFrame& frame, int index,
                                   const MotionOptions& options) {
  const int n = static_cast<int>(frame.points.size());
  if (n < std::max(4, options.min_frame_points))
    return Error(ErrorCode::kDegenerate,
                 strprintf("trigger frame %d (line %.1f) has %d points; a pose needs at least %d", index, frame.line, n,
                           std::max(4, options.min_frame_points)));
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const FramePoint& p : frame.points) {
    object.emplace_back(p.target.x(), p.target.y(), 0.0);
    const Eigen::Vector2d xn = rig.frame_camera.unproject(p.pixel);
    image.emplace_back(xn.x(), xn.y());
  }
  cv::Mat rvec, tvec;
  bool ok = false;
  try {
    ok = cv::solvePnP(object, image, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), rvec, tvec, false, cv::SOLVEPNP_IPPE);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok)
    return Error(ErrorCode::kDegenerate,
                 strprintf("trigger frame %d (line %.1f): no target pose from its %d points", index, frame.line, n));
  const Rigid3d frame_from_target =
      Rigid3d::from_rotation_vector(Eigen::Vector3d(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2)),
                                    Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
  const Rigid3d line_from_target = rig.camera.line_from_frame * frame_from_target;
  TriggerPose pose;
  pose.line = frame.line;
  pose.r = line_from_target.rotation_vector();
  pose.t = line_from_target.translation;
  double zero_v[3] = {0, 0, 0};
  ceres::Problem problem;
  const Rigid3d frame_from_line = rig.camera.line_from_frame.inverse();
  for (const FramePoint& p : frame.points)
    problem.AddResidualBlock(TriggerFrameResidual::create(0.0, p.target, p.pixel, options.frame_sigma_px,
                                                          frame_from_line, rig.frame_camera),
                             nullptr, pose.r.data(), pose.t.data(), zero_v);
  problem.SetParameterBlockConstant(zero_v);
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = options.max_iterations;
  o.function_tolerance = 1e-14;
  o.gradient_tolerance = 1e-14;
  o.parameter_tolerance = 1e-14;
  o.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = {pose.r.data(), pose.t.data()};
  ceres::CRSMatrix crs;
  if (!summary.IsSolutionUsable() || !problem.Evaluate(eo, nullptr, nullptr, nullptr, &crs))
    return Error(ErrorCode::kNotConverged, strprintf("trigger frame %d: the pose refinement failed", index));
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int i = crs.rows[r]; i < crs.rows[r + 1]; ++i) J(r, crs.cols[i]) = crs.values[i];
  const Eigen::Matrix<double, 6, 6> N = J.transpose() * J;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(N);
  if (!(eig.eigenvalues().minCoeff() > 1e-12 * eig.eigenvalues().maxCoeff()))
    return Error(ErrorCode::kDegenerate, strprintf("trigger frame %d: its points do not determine the pose", index));
  pose.covariance = N.inverse();
  return pose;
}

// Weighted least squares of the trigger poses: r_j = r0 + line_j w (with_rotation), t_j = t0 + line_j V.
// theta = (V, r0, t0[, w]).
struct PoseFit {
  Eigen::VectorXd theta;
  Eigen::MatrixXd covariance;
  double chi2 = 0;
};

PoseFit fit_poses(const std::vector<TriggerPose>& poses, bool with_rotation) {
  const int p = with_rotation ? 12 : 9;
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(p, p);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(p);
  // Rotation vectors relative to the first trigger's (they differ by far less than pi).
  std::vector<Eigen::MatrixXd> A;
  std::vector<Eigen::Matrix<double, 6, 1>> z;
  std::vector<Eigen::Matrix<double, 6, 6>> W;
  for (const TriggerPose& tp : poses) {
    Eigen::MatrixXd Aj = Eigen::MatrixXd::Zero(6, p);
    Aj.block<3, 3>(0, 3).setIdentity();  // r0
    Aj.block<3, 3>(3, 0) = tp.line * Eigen::Matrix3d::Identity();  // V
    Aj.block<3, 3>(3, 6).setIdentity();  // t0
    if (with_rotation) Aj.block<3, 3>(0, 9) = tp.line * Eigen::Matrix3d::Identity();
    Eigen::Matrix<double, 6, 1> zj;
    zj << tp.r, tp.t;
    const Eigen::Matrix<double, 6, 6> Wj = tp.covariance.inverse();
    N += Aj.transpose() * Wj * Aj;
    b += Aj.transpose() * Wj * zj;
    A.push_back(Aj);
    z.push_back(zj);
    W.push_back(Wj);
  }
  PoseFit fit;
  fit.covariance = N.inverse();
  fit.theta = fit.covariance * b;
  for (size_t j = 0; j < poses.size(); ++j) {
    const Eigen::Matrix<double, 6, 1> e = z[j] - A[j] * fit.theta;
    fit.chi2 += e.dot(W[j] * e);
  }
  return fit;
}

Status check_inputs(const CalibrationState& rig, const MotionOptions& options) {
  if (Status s = options.check(); !s) return s;
  if (Status s = rig.camera.intrinsics.check(); !s) return s.error().with_context("motion calibration: rig");
  return Status::ok();
}

// Scan points seen by the line camera must lie on its sensor.
Status check_in_view(const LineScanIntrinsics& in, const ScanObservations& obs) {
  if (in.sensor_pixels <= 0) return Status::ok();
  for (size_t i = 0; i < obs.scan_points.size(); ++i) {
    const double v = obs.scan_points[i].scan.y();
    if (!(v >= -0.5 && v <= in.sensor_pixels - 0.5))
      return Error(ErrorCode::kInvalidArgument,
                   strprintf("scan point %zu at v = %.1f px is outside the %d-pixel sensor: the target leaves the view",
                             i, v, in.sensor_pixels));
  }
  return Status::ok();
}

// The trigger poses and the rotation fitted across them; an error above options.max_rotation_deg.
Expected<std::vector<TriggerPose>> trigger_poses(const CalibrationState& rig, const ScanObservations& obs,
                                                 const MotionOptions& options, double* rotation_deg) {
  if (Status s = rig.frame_camera.check(); !s) return s.error().with_context("motion calibration: frame camera");
  std::vector<TriggerPose> poses;
  for (size_t j = 0; j < obs.frames.size(); ++j) {
    Expected<TriggerPose> p = trigger_pose(rig, obs.frames[j], static_cast<int>(j), options);
    if (!p) return p.error();
    poses.push_back(*p);
  }
  *rotation_deg = 0;
  if (poses.size() >= 2) {
    double lo = poses.front().line, hi = lo;
    for (const TriggerPose& p : poses) {
      lo = std::min(lo, p.line);
      hi = std::max(hi, p.line);
    }
    if (!(hi - lo > 0))
      return Error(ErrorCode::kDegenerate, "the trigger frames are all at the same line: they do not determine V");
    // The rotation rate w (rad per line) across the triggers, and its noise: an error when the
    // rotation over the span exceeds the threshold by more than 3 sigma of the fit (a frame pose's
    // tilt is far less certain than its translation, so the noise alone can exceed 0.05 degrees).
    const PoseFit rot = fit_poses(poses, true);
    const Eigen::Vector3d w = rot.theta.segment<3>(9);
    const double wn = w.norm();
    const double sigma_w = wn > 0 ? std::sqrt(std::max(0.0, (w.transpose() * rot.covariance.block<3, 3>(9, 9) * w)(0) /
                                                           (wn * wn)))
                                  : std::sqrt(rot.covariance.block<3, 3>(9, 9).trace() / 3);
    *rotation_deg = wn * (hi - lo) * kDeg;
    const double sigma_deg = sigma_w * (hi - lo) * kDeg;
    if (*rotation_deg > options.max_rotation_deg + 3 * sigma_deg)
      return Error(ErrorCode::kInvalidArgument,
                   strprintf("the target rotates by %.3f degrees (+- %.3f) between the first and the last trigger "
                             "frame (lines %.0f to %.0f), above max_rotation_deg = %.3f by more than 3 sigma: the "
                             "motion model is a pure translation; fix the target to the transport",
                             *rotation_deg, sigma_deg, lo, hi, options.max_rotation_deg));
  }
  return poses;
}

ScanGeometry geometry_of(const LineScanIntrinsics& in, const Eigen::VectorXd& theta) {
  ScanGeometry g;
  g.intrinsics = in;
  g.velocity = theta.head<3>();
  g.line_from_target = Rigid3d::from_rotation_vector(theta.segment<3>(3), theta.segment<3>(6));
  return g;
}

void fill_crlb(const CalibrationState& rig, const ScanObservations& obs, const MotionOptions& options,
               MotionCalibration* m) {
  Expected<Eigen::MatrixXd> c = motion_crlb(rig, m->geometry, obs, options);
  if (c) m->crlb = *c;
}

}  // namespace

Status MotionOptions::check() const {
  if (!(scan_sigma_px > 0) || !(edge_sigma_px > 0) || !(frame_sigma_px > 0))
    return Error(ErrorCode::kInvalidArgument, "motion options: scan_sigma_px, edge_sigma_px and frame_sigma_px must be > 0");
  if (!(max_rotation_deg >= 0))
    return Error(ErrorCode::kInvalidArgument, "motion options: max_rotation_deg must be >= 0");
  if (min_scan_points < 6)
    return Error(ErrorCode::kInvalidArgument, "motion options: min_scan_points must be >= 6 (the DLT's 11 unknowns)");
  if (min_frame_points < 4)
    return Error(ErrorCode::kInvalidArgument, "motion options: min_frame_points must be >= 4 (a pose of a plane)");
  if (max_iterations < 1) return Error(ErrorCode::kInvalidArgument, "motion options: max_iterations must be >= 1");
  if (!use_scan_points && !use_edge_points && !use_frames)
    return Error(ErrorCode::kInvalidArgument, "motion options: no observation group in use");
  return Status::ok();
}

double MotionCalibration::stddev(int i) const {
  if (covariance.rows() <= i || i < 0) return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt(covariance(i, i));
}

Eigen::VectorXd motion_parameters(const ScanGeometry& g, bool with_intrinsics) {
  std::vector<double> p;
  for (int i = 0; i < 3; ++i) p.push_back(g.velocity[i]);
  const Eigen::Vector3d r = g.line_from_target.rotation_vector();
  for (int i = 0; i < 3; ++i) p.push_back(r[i]);
  for (int i = 0; i < 3; ++i) p.push_back(g.line_from_target.translation[i]);
  if (with_intrinsics) {
    p.push_back(g.intrinsics.f);
    p.push_back(g.intrinsics.v0);
    const auto free = free_coefficients(g.intrinsics.distortion);
    for (int i = 0; i < 4; ++i)
      if (free[i]) p.push_back(g.intrinsics.k[i]);
  }
  return Eigen::Map<const Eigen::VectorXd>(p.data(), static_cast<Eigen::Index>(p.size()));
}

Expected<MotionCalibration> calibrate_motion_frames_only(const CalibrationState& rig, const ScanObservations& obs,
                                                         const MotionOptions& options) {
  if (Status s = check_inputs(rig, options); !s) return s.error();
  if (obs.frames.size() < 2)
    return Error(ErrorCode::kDegenerate,
                 strprintf("frames-only motion: %zu trigger frames; V needs at least 2 at different lines",
                           obs.frames.size()));
  MotionCalibration m;
  m.estimator = "frames-only";
  Expected<std::vector<TriggerPose>> poses = trigger_poses(rig, obs, options, &m.scan_rotation_deg);
  if (!poses) return poses.error();
  const PoseFit fit = fit_poses(*poses, false);
  m.geometry = geometry_of(rig.camera.intrinsics, fit.theta);
  if (Status s = m.geometry.check(); !s) return s.error().with_context("frames-only motion");
  if (Status s = check_in_view(rig.camera.intrinsics, obs); !s) return s.error();
  m.parameters = fit.theta;
  m.covariance = fit.covariance;
  m.chi2 = fit.chi2;
  m.degrees_of_freedom = 6 * static_cast<int>(poses->size()) - 9;
  m.parameter_names = {"V_x", "V_y", "V_z", "r1", "r2", "r3", "t1", "t2", "t3"};
  m.parameter_units = {"m/line", "m/line", "m/line", "rad", "rad", "rad", "m", "m", "m"};
  double chi2 = 0;
  detail::motion_residuals(rig, obs, options, m.geometry, &m.residuals, &chi2);
  MotionOptions frames_only = options;
  frames_only.use_scan_points = frames_only.use_edge_points = false;
  frames_only.use_frames = true;
  frames_only.refine_line_intrinsics = false;
  fill_crlb(rig, obs, frames_only, &m);
  m.success = true;
  m.termination = "linear least squares";
  m.message = strprintf("V from %zu trigger poses (rotation across them %.4f deg)", poses->size(), m.scan_rotation_deg);
  return m;
}

Expected<MotionCalibration> calibrate_motion_joint(const CalibrationState& rig, const ScanObservations& obs,
                                                   const MotionOptions& options, const ScanGeometry& initial) {
  if (Status s = check_inputs(rig, options); !s) return s.error();
  if (Status s = initial.check(); !s) return s.error().with_context("joint motion: initial value");
  if (Status s = check_in_view(rig.camera.intrinsics, obs); !s) return s.error();
  MotionCalibration m;
  m.estimator = "joint";
  if (options.use_frames && obs.frames.size() >= 2) {
    Expected<std::vector<TriggerPose>> poses = trigger_poses(rig, obs, options, &m.scan_rotation_deg);
    if (!poses) return poses.error();
  }
  detail::MotionProblem problem(rig, obs, options, initial);
  const int np = problem.num_parameters();
  if (problem.num_residuals() <= np)
    return Error(ErrorCode::kDegenerate,
                 strprintf("joint motion: %d residuals for %d parameters: too few corners, edges or frame points",
                           problem.num_residuals(), np));
  const ceres::Solver::Summary summary = problem.solve(options.max_iterations);
  m.termination = summary.message;
  m.iterations = static_cast<int>(summary.iterations.size());
  m.geometry = problem.geometry();
  problem.describe(&m.parameter_names, &m.parameter_units);
  m.parameters = motion_parameters(m.geometry, np > 9);
  if (!summary.IsSolutionUsable())
    return Error(ErrorCode::kNotConverged, "joint motion: the solver failed: " + summary.message);
  if (Status s = m.geometry.check(); !s) return s.error().with_context("joint motion");
  detail::motion_residuals(rig, obs, options, m.geometry, &m.residuals, &m.chi2);
  m.degrees_of_freedom = problem.num_residuals() - np;
  if (options.compute_covariance) {
    Eigen::MatrixXd C;
    if (!problem.covariance(&C))
      return Error(ErrorCode::kDegenerate,
                   "joint motion: the observations do not determine V and the pose (one scan of a planar target "
                   "leaves a one-parameter family: add trigger frames or a second scan)");
    m.covariance = C;
    m.crlb = C;  // the joint problem's own bound at the estimate
  }
  m.success = summary.termination_type == ceres::CONVERGENCE;
  m.message = strprintf("joint MLE: %d residuals, chi2/dof = %.3f", problem.num_residuals(),
                        m.chi2 / std::max(1, m.degrees_of_freedom));
  return m;
}

Expected<MotionCalibration> calibrate_motion_joint(const CalibrationState& rig, const ScanObservations& obs,
                                                   const MotionOptions& options) {
  if (Status s = check_inputs(rig, options); !s) return s.error();
  if (options.use_frames && obs.frames.size() >= 2) {
    Expected<MotionCalibration> start = calibrate_motion_frames_only(rig, obs, options);
    if (!start) return start.error();
    return calibrate_motion_joint(rig, obs, options, start->geometry);
  }
  if (static_cast<int>(obs.scan_points.size()) < options.min_scan_points)
    return Error(ErrorCode::kDegenerate,
                 strprintf("joint motion: no start: %zu trigger frames (2 needed) and %zu scan corners (%d needed for "
                           "the closed form)",
                           obs.frames.size(), obs.scan_points.size(), options.min_scan_points));
  ClosedFormMotionOptions co;
  co.min_points = options.min_scan_points;
  Expected<std::vector<ScanGeometry>> start = closed_form_motion_scans(rig.camera.intrinsics, {obs.scan_points}, co);
  if (!start) return start.error();
  return calibrate_motion_joint(rig, obs, options, start->front());
}

Expected<Eigen::MatrixXd> motion_crlb(const CalibrationState& rig, const ScanGeometry& truth,
                                      const ScanObservations& design, const MotionOptions& options) {
  if (Status s = options.check(); !s) return s.error();
  if (Status s = truth.check(); !s) return s.error();
  detail::MotionProblem problem(rig, design, options, truth);
  Eigen::MatrixXd C;
  if (!problem.covariance(&C))
    return Error(ErrorCode::kDegenerate, "motion CRLB: the design does not determine V and the pose");
  return C;
}

Expected<StaticUncertainty> static_uncertainty(const CalibrationState& rig, const ParameterCovariance& S,
                                               const ScanObservations& obs, const MotionOptions& options,
                                               const MotionCalibration& joint) {
  if (Status s = check_inputs(rig, options); !s) return s.error();
  if (!S.valid || S.covariance.rows() != static_cast<Eigen::Index>(S.names.size()))
    return Error(ErrorCode::kInvalidArgument, "static uncertainty: the static calibration has no covariance");
  const int np = static_cast<int>(joint.covariance.rows());
  if (np < 9 || joint.covariance.cols() != np)
    return Error(ErrorCode::kInvalidArgument, "static uncertainty: the joint estimate has no covariance");
  const bool refined = np > 9;
  // The rig as the joint estimate saw it: its line intrinsics are the estimate's.
  LineScanCamera camera = rig.camera;
  camera.intrinsics = joint.geometry.intrinsics;
  auto residuals_at = [&](const LineScanCamera& c, const FrameCamera& fc, Eigen::VectorXd* r, Eigen::MatrixXd* J) {
    CalibrationState state = rig;
    state.camera = c;
    state.frame_camera = fc;
    ScanGeometry g = joint.geometry;
    g.intrinsics = c.intrinsics;
    detail::MotionProblem problem(state, obs, options, g);
    return problem.evaluate(r, J);
  };
  Eigen::MatrixXd J;
  if (!residuals_at(camera, rig.frame_camera, nullptr, &J) || J.cols() != np)
    return Error(ErrorCode::kInternal, "static uncertainty: the joint problem could not be evaluated");
  StaticUncertainty out;
  std::vector<int> index;
  std::vector<Eigen::VectorXd> columns;
  for (size_t i = 0; i < S.names.size(); ++i) {
    const std::string& name = S.names[i];
    const bool line_intrinsic = name == "f" || name == "v0" || (name.rfind("k", 0) == 0);
    if (refined && line_intrinsic) continue;
    const double sigma = std::sqrt(std::max(0.0, S.covariance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i))));
    Expected<double> value = rig_parameter(name, camera, rig.frame_camera);
    if (!value || !(sigma > 0)) continue;
    const double h = 1e-2 * sigma;
    Eigen::VectorXd rp, rm;
    bool ok = true;
    for (int side : {+1, -1}) {
      LineScanCamera c = camera;
      FrameCamera fc = rig.frame_camera;
      if (Status s = set_rig_parameter(name, *value + side * h, &c, &fc); !s) ok = false;
      if (ok && !residuals_at(c, fc, side > 0 ? &rp : &rm, nullptr)) ok = false;
    }
    if (!ok || rp.size() != J.rows() || rm.size() != J.rows()) continue;
    out.parameters.push_back(name);
    index.push_back(static_cast<int>(i));
    columns.push_back((rp - rm) / (2 * h));
  }
  const int ns = static_cast<int>(index.size());
  Eigen::MatrixXd Js(J.rows(), ns), Sp(ns, ns);
  for (int a = 0; a < ns; ++a) {
    Js.col(a) = columns[static_cast<size_t>(a)];
    for (int b = 0; b < ns; ++b) Sp(a, b) = S.covariance(index[static_cast<size_t>(a)], index[static_cast<size_t>(b)]);
  }
  out.sensitivity = -joint.covariance * J.transpose() * Js;
  out.added = out.sensitivity * Sp * out.sensitivity.transpose();
  out.covariance = joint.covariance + out.added;
  return out;
}

Expected<MotionEstimates> calibrate_motion(const CalibrationState& rig, const ScanObservations& obs,
                                           const MotionOptions& options, bool estimate_noise) {
  MotionEstimates out;
  out.options = options;
  auto run = [&](const MotionOptions& mo, const ScanGeometry* start) -> Status {
    out.frames_only.reset();
    if (obs.frames.size() >= 2) {
      auto f = calibrate_motion_frames_only(rig, obs, mo);
      if (!f) return f.error().with_context("frames-only");
      out.frames_only = *f;
    }
    auto j = start              ? calibrate_motion_joint(rig, obs, mo, *start)
             : out.frames_only ? calibrate_motion_joint(rig, obs, mo, out.frames_only->geometry)
                               : calibrate_motion_joint(rig, obs, mo);
    if (!j) return j.error().with_context("joint");
    out.joint = *j;
    return Status::ok();
  };
  if (Status s = run(options, nullptr); !s) return s.error();
  if (!estimate_noise || !out.joint.success) return out;
  // A floor keeps an exact (rendered noise-free) fit's covariance finite.
  constexpr double kMinSigmaPx = 1e-3;
  MotionOptions mo = options;
  const MotionResiduals& r = out.joint.residuals;
  if (!r.scan.empty()) mo.scan_sigma_px = std::max(r.scan_rms, kMinSigmaPx);
  if (!r.edges.empty()) mo.edge_sigma_px = std::max(r.edge_rms, kMinSigmaPx);
  if (!r.frames.empty()) mo.frame_sigma_px = std::max(r.frame_rms, kMinSigmaPx);
  const ScanGeometry start = out.joint.geometry;
  if (Status s = run(mo, &start); !s) return s.error();
  out.options = mo;
  out.noise_estimated = true;
  return out;
}

}  // namespace lscal

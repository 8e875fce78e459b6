#include "lscal/calib/motion/motion_outputs.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Dense>

#include "core/strprintf.h"
#include "lscal/calib/motion/rectification.h"

namespace lscal {
namespace {

using detail::strprintf;

enum Out { kSpeed, kVx, kVy, kVz, kAlong, kAcross, kAcrossW, kShear, kRate, kDivider, kNumOut };

// The geometry of parameter vector p (MotionCalibration order) on top of `base`.
ScanGeometry geometry_from(const ScanGeometry& base, const Eigen::VectorXd& p) {
  ScanGeometry g = base;
  g.velocity = p.head<3>();
  g.line_from_target = Rigid3d::from_rotation_vector(p.segment<3>(3), p.segment<3>(6));
  if (p.size() > 9) {
    g.intrinsics.f = p[9];
    g.intrinsics.v0 = p[10];
    const auto free = free_coefficients(g.intrinsics.distortion);
    int j = 11;
    for (int i = 0; i < 4; ++i)
      if (free[i] && j < p.size()) g.intrinsics.k[i] = p[j++];
  }
  return g;
}

Expected<Eigen::Matrix<double, kNumOut, 1>> evaluate(const ScanGeometry& g, const MotionOutputsOptions& o, double v) {
  Eigen::Matrix<double, kNumOut, 1> out;
  out.setConstant(std::numeric_limits<double>::quiet_NaN());
  const double speed = g.velocity.norm();
  out[kSpeed] = speed * 1e3;
  for (int i = 0; i < 3; ++i) out[kVx + i] = g.velocity[i] * 1e3;
  // The line at which the target's origin crosses the view plane.
  const double u = -g.line_from_target.translation.x() / g.velocity.x();
  Expected<Eigen::Vector2d> q = scan_to_target(g, {u, v});
  if (!q) return q.error();
  const Eigen::Matrix2d J = scan_jacobian(g, *q);
  if (!(std::abs(J.determinant()) > 0))
    return Error(ErrorCode::kDegenerate, "motion outputs: the scan does not map the target plane one to one");
  const Eigen::Matrix2d Ji = J.inverse();
  const double along = Ji.col(0).norm(), across = Ji.col(1).norm();
  out[kAlong] = along * 1e3;
  out[kAcross] = across * 1e3;
  Expected<double> s = g.intrinsics.unproject(v);
  if (!s) return s.error();
  if (o.working_distance_m > 0) out[kAcrossW] = o.working_distance_m / g.intrinsics.derivative(*s) * 1e3;
  out[kShear] = std::acos(std::min(1.0, std::abs(g.velocity.x()) / speed)) * 180.0 / M_PI;
  if (o.clock.kind == LineClock::Kind::kTime) {
    if (o.speed_m_per_s > 0) out[kRate] = o.speed_m_per_s * along / (speed * across);
  } else {
    out[kDivider] = across * speed / (along * o.clock.metres_per_tick);
  }
  return out;
}

}  // namespace

Status MotionOutputsOptions::check() const {
  if (!(working_distance_m >= 0))
    return Error(ErrorCode::kInvalidArgument, "motion outputs: working_distance_m must be >= 0");
  if (clock.kind == LineClock::Kind::kEncoder) {
    if (!(clock.metres_per_tick > 0))
      return Error(ErrorCode::kInvalidArgument, "motion outputs: the encoder clock needs metres_per_tick > 0");
  } else if (!(speed_m_per_s >= 0)) {
    return Error(ErrorCode::kInvalidArgument, "motion outputs: speed_m_per_s must be >= 0");
  }
  return Status::ok();
}

Expected<MotionOutputs> motion_outputs(const MotionCalibration& calibration, const MotionOutputsOptions& options) {
  if (Status s = options.check(); !s) return s.error();
  const ScanGeometry& g = calibration.geometry;
  if (Status s = g.check(); !s) return s.error();
  const double v = std::isfinite(options.v_px) ? options.v_px : g.intrinsics.v0;
  Expected<Eigen::Matrix<double, kNumOut, 1>> value = evaluate(g, options, v);
  if (!value) return value.error();
  Eigen::Matrix<double, kNumOut, 1> sigma;
  sigma.setConstant(std::numeric_limits<double>::quiet_NaN());
  const Eigen::VectorXd p = calibration.parameters.size() >= 9 ? calibration.parameters : motion_parameters(g, false);
  const Eigen::MatrixXd& C = calibration.covariance;
  if (C.rows() == p.size() && C.cols() == p.size()) {
    // First-order propagation with central differences; steps scaled to each parameter's sigma.
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(kNumOut, p.size());
    bool ok = true;
    for (Eigen::Index i = 0; i < p.size() && ok; ++i) {
      const double h = std::max(1e-3 * std::sqrt(std::max(C(i, i), 0.0)), 1e-12 * (1.0 + std::abs(p[i])));
      Eigen::VectorXd a = p, b = p;
      a[i] += h;
      b[i] -= h;
      Expected<Eigen::Matrix<double, kNumOut, 1>> fa = evaluate(geometry_from(g, a), options, v);
      Expected<Eigen::Matrix<double, kNumOut, 1>> fb = evaluate(geometry_from(g, b), options, v);
      ok = fa && fb;
      if (ok) D.col(i) = (*fa - *fb) / (2 * h);
    }
    if (ok) sigma = (D * C * D.transpose()).diagonal().cwiseMax(0.0).cwiseSqrt();
  }
  auto q = [&](int i, const char* unit) { return Quantity{(*value)[i], sigma[i], unit}; };
  MotionOutputs out;
  out.speed_mm_per_line = q(kSpeed, "mm/line");
  for (int i = 0; i < 3; ++i) out.velocity_mm_per_line[i] = q(kVx + i, "mm/line");
  out.along_track_mm_per_line = q(kAlong, "mm/line");
  out.across_track_mm_per_px = q(kAcross, "mm/px");
  out.across_track_at_distance_mm_per_px = q(kAcrossW, "mm/px");
  out.shear_deg = q(kShear, "deg");
  out.square_pixel_line_rate_hz = q(kRate, "Hz");
  out.square_pixel_encoder_divider = q(kDivider, "ticks/line");
  out.along_track_mm_per_tick = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(), "mm/tick"};
  if (options.clock.kind == LineClock::Kind::kEncoder) {
    const double ticks = std::max(options.clock.encoder_divider, 1);
    out.along_track_mm_per_tick = {(*value)[kAlong] / ticks, sigma[kAlong] / ticks, "mm/tick"};
    out.encoder_divider = std::max(1, static_cast<int>(std::lround((*value)[kDivider])));
    out.encoder_aspect = (*value)[kAlong] / (*value)[kAcross] * out.encoder_divider /
                         (g.velocity.norm() / options.clock.metres_per_tick);
  }
  return out;
}

Expected<TargetPoint> scan_to_target_with_covariance(const MotionCalibration& calibration,
                                                     const Eigen::Vector2d& scan_uv) {
  const ScanGeometry& g = calibration.geometry;
  Expected<Eigen::Vector2d> xy = scan_to_target(g, scan_uv);
  if (!xy) return xy.error();
  TargetPoint out;
  out.xy = *xy;
  const Eigen::MatrixXd& C = calibration.covariance;
  if (C.rows() < 9 || C.rows() != C.cols() || C.rows() != calibration.parameters.size()) return out;
  Expected<Eigen::Matrix2d> cov = position_covariance_at_scan(g, C, scan_uv);
  if (!cov) return cov.error();
  out.covariance = *cov;
  return out;
}

std::string motion_summary_text(const MotionCalibration& c, const MotionOutputs& o, const MotionOutputsOptions& options) {
  auto pm = [](const Quantity& q, int digits) {
    std::string s = strprintf("%.*f", digits, q.value);
    if (std::isfinite(q.sigma)) s += " +- " + strprintf("%.*f", digits, q.sigma);
    return s + " " + q.unit;
  };
  std::string t;
  t += strprintf("motion (%s): V = (%s, %s, %s)\n", c.estimator.c_str(), pm(o.velocity_mm_per_line[0], 6).c_str(),
                 pm(o.velocity_mm_per_line[1], 6).c_str(), pm(o.velocity_mm_per_line[2], 6).c_str());
  t += "  |V| = " + pm(o.speed_mm_per_line, 6) + ", shear from the view-plane normal " + pm(o.shear_deg, 4) + "\n";
  t += "  along-track pixel size on the target " + pm(o.along_track_mm_per_line, 6) + ", across-track " +
       pm(o.across_track_mm_per_px, 6) + "\n";
  if (std::isfinite(o.along_track_mm_per_tick.value))
    t += strprintf("  encoder clock (%d pulses per line): along-track ", options.clock.encoder_divider) + pm(o.along_track_mm_per_tick, 6) +
         " per encoder pulse\n";
  if (std::isfinite(o.across_track_at_distance_mm_per_px.value))
    t += strprintf("  across-track at %.3f m: ", options.working_distance_m) + pm(o.across_track_at_distance_mm_per_px, 6) + "\n";
  if (std::isfinite(o.square_pixel_line_rate_hz.value))
    t += strprintf("  square pixels at %.3f m/s: line rate ", options.speed_m_per_s) + pm(o.square_pixel_line_rate_hz, 1) + "\n";
  if (o.encoder_divider > 0)
    t += strprintf("  square pixels: encoder divider %d (exact %.3f; pixel aspect along/across %.4f)\n", o.encoder_divider,
                   o.square_pixel_encoder_divider.value, o.encoder_aspect);
  if (c.degrees_of_freedom > 0)
    t += strprintf("  chi2/dof = %.3f (%d dof), rotation across the triggers %.4f deg\n", c.chi2 / c.degrees_of_freedom,
                   c.degrees_of_freedom, c.scan_rotation_deg);
  return t;
}

}  // namespace lscal

#include "lscal/calib/estimate/view_plane_accuracy.h"

#include <algorithm>
#include <cmath>

#include "core/strprintf.h"

#include "lscal/calib/estimate/rig_parameters.h"

namespace lscal {

Status AccuracyTarget::check() const {
  if (Status s = kPositionMmLimits.check("accuracy.position_mm", position_mm); !s) return s;
  return kWorkingDistanceMLimits.check("accuracy.working_distance_m", working_distance_m);
}

std::vector<double> sensor_samples(const LineScanIntrinsics& in, int samples) {
  const double last = in.sensor_pixels > 0 ? in.sensor_pixels - 1.0 : 2.0 * in.v0;
  std::vector<double> v;
  for (int i = 0; i < samples; ++i) v.push_back(samples > 1 ? last * i / (samples - 1.0) : 0.5 * last);
  return v;
}

WorkingPlane working_plane(const LineScanCamera& reference, double distance_m) {
  const Rigid3d frame_from_line = reference.line_from_frame.inverse();
  const Eigen::Matrix3d R = frame_from_line.rotation_matrix();
  WorkingPlane p;
  p.distance_m = distance_m;
  p.origin = frame_from_line * Eigen::Vector3d(0.0, 0.0, distance_m);
  p.across = R.col(0);
  p.along = R.col(1);
  p.normal = R.col(2);
  return p;
}

Expected<Eigen::Vector2d> point_on_plane(const LineScanCamera& camera, const WorkingPlane& plane, double v) {
  auto s = camera.intrinsics.unproject(v);
  if (!s) return s.error();
  const Rigid3d frame_from_line = camera.line_from_frame.inverse();
  const Eigen::Vector3d centre = frame_from_line.translation;
  const Eigen::Vector3d ray = frame_from_line.rotation * Eigen::Vector3d(0.0, *s, 1.0);
  const double den = plane.normal.dot(ray);
  if (!(std::abs(den) > 1e-9))
    return Error(ErrorCode::kDegenerate, "sensor pixel " + std::to_string(v) + " looks parallel to the working plane");
  const Eigen::Vector3d x = centre + (plane.normal.dot(plane.origin - centre) / den) * ray;
  return Eigen::Vector2d(plane.along.dot(x - plane.origin), plane.across.dot(x - plane.origin));
}

Expected<Eigen::MatrixXd> point_on_plane_jacobian(const LineScanCamera& camera, const std::vector<std::string>& names,
                                                  const Eigen::VectorXd& steps, const WorkingPlane& plane, double v) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2, static_cast<Eigen::Index>(names.size()));
  FrameCamera frame;  // the point is in frame coordinates: the frame camera's own parameters do not move it
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i].rfind("frame.", 0) == 0) continue;
    auto value = rig_parameter(names[i], camera, frame);
    if (!value) return value.error();
    const double h = steps[static_cast<Eigen::Index>(i)];
    LineScanCamera plus = camera, minus = camera;
    if (Status s = set_rig_parameter(names[i], *value + h, &plus, &frame); !s) return s.error();
    if (Status s = set_rig_parameter(names[i], *value - h, &minus, &frame); !s) return s.error();
    auto a = point_on_plane(plus, plane, v), b = point_on_plane(minus, plane, v);
    if (!a) return a.error();
    if (!b) return b.error();
    J.col(static_cast<Eigen::Index>(i)) = (*a - *b) / (2.0 * h);
  }
  return J;
}

Expected<PositionErrorProfile> position_error_profile(const LineScanCamera& camera, const ParameterCovariance& covariance,
                                                      double working_distance_m, int samples) {
  if (!covariance.valid) return Error(ErrorCode::kInvalidArgument, "position error: the covariance is not available");
  const WorkingPlane plane = working_plane(camera, working_distance_m);
  // Steps of a thousandth of each parameter's own sigma: well inside the linear range.
  const Eigen::VectorXd steps = (1e-3 * covariance.covariance.diagonal().cwiseMax(0.0).cwiseSqrt()).cwiseMax(1e-12);
  PositionErrorProfile out;
  out.working_distance_m = working_distance_m;
  out.worst_mm = 0.0;
  for (double v : sensor_samples(camera.intrinsics, samples)) {
    auto J = point_on_plane_jacobian(camera, covariance.names, steps, plane, v);
    if (!J) return J.error();
    const Eigen::Matrix2d C = *J * covariance.covariance * J->transpose();
    SensorPositionError e;
    e.v_px = v;
    e.along_mm = 1e3 * std::sqrt(std::max(0.0, C(0, 0)));
    e.across_mm = 1e3 * std::sqrt(std::max(0.0, C(1, 1)));
    e.radius_mm = std::hypot(e.along_mm, e.across_mm);
    if (e.radius_mm > out.worst_mm) out.worst_mm = e.radius_mm, out.worst_v_px = v;
    out.points.push_back(e);
  }
  return out;
}

std::string sensor_parts_text(const PositionErrorProfile& profile, double target_mm) {
  const size_t n = profile.points.size();
  if (n == 0) return "";
  const char* names[3] = {"low-v end", "middle", "high-v end"};
  std::string text;
  for (size_t part = 0; part < 3; ++part) {
    const size_t begin = part * n / 3, end = std::max(begin + 1, (part + 1) * n / 3);
    double worst = 0.0;
    for (size_t i = begin; i < std::min(end, n); ++i) worst = std::max(worst, profile.points[i].radius_mm);
    text += detail::strprintf("%s%s %.3g mm (%.2f x target)", part ? ", " : "", names[part], worst, worst / target_mm);
  }
  return text;
}

Expected<AccuracyReport> accuracy_against_target(const LineScanCamera& camera, const ParameterCovariance& covariance,
                                                 const AccuracyTarget& target) {
  if (Status s = target.check(); !s) return s.error();
  if (!target.set()) return Error(ErrorCode::kInvalidArgument, "accuracy: no target (position_mm is 0)");
  auto profile = position_error_profile(camera, covariance, target.working_distance_m);
  if (!profile) return profile.error();
  AccuracyReport r;
  r.target = target;
  r.profile = std::move(*profile);
  for (const auto& p : r.profile.points) r.within += p.radius_mm <= target.position_mm;
  r.met = r.profile.meets(target.position_mm);
  r.summary = detail::strprintf("%s: position error on the view plane at %.3g m at most %.3g mm (pixel %.0f), target %.3g mm; %d of %zu sensor positions within it (",
                r.met ? "Accuracy target met" : "Accuracy target NOT met", target.working_distance_m, r.profile.worst_mm,
                r.profile.worst_v_px, target.position_mm, r.within, r.profile.points.size()) +
              sensor_parts_text(r.profile, target.position_mm) + ").";
  return r;
}

}  // namespace lscal

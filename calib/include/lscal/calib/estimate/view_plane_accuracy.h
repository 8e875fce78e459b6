// How well a calibration locates what each sensor pixel sees, in the units the user thinks in:
// millimetres on a working plane at a stated distance.
//
// The working plane is the plane Z_line = D of a reference calibration (D along the line camera's
// optical axis), held fixed in the frame camera's coordinates (the rig's reference, to which every
// pattern pose is measured). Sensor pixel v of a calibration looks along its ray
// x_frame = C + lambda R^T (0, s, 1), s = d^-1((v - v0) / f); where that ray meets the plane has two
// coordinates in it: *along* the sensor line (the line camera's Y axis) and *across* the view plane
// (its X axis: how far the view plane has moved on the object). The position error at v is the
// covariance of that point propagated from the parameters' full covariance (f, v0, distortion,
// line_from_frame; a refined frame camera does not move it); its radius sqrt(var_along +
// var_across) is what a target in mm is compared with, at every sensor position.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/core/limits.h"
#include "lscal/calib/estimate/calibration_result.h"
#include "lscal/calib/model/line_camera.h"

namespace lscal {

// The accuracy the user needs: a position error on the view plane at a working distance.
struct AccuracyTarget {
  double position_mm = 0.0;         // 1-sigma radius at every sensor position; 0: no target
  double working_distance_m = 1.0;  // along the line camera's optical axis
  static constexpr Limits kPositionMmLimits = Limits::above(0, 1e4).or_also(0, "no target");
  static constexpr Limits kWorkingDistanceMLimits = Limits::above(0, 1e3);
  bool set() const { return position_mm > 0; }
  Status check() const;
};

// Sensor positions at which profiles are evaluated: `samples` pixels evenly spread from the first
// to the last pixel of the sensor (both ends included).
inline constexpr int kProfileSamples = 33;
std::vector<double> sensor_samples(const LineScanIntrinsics& intrinsics, int samples = kProfileSamples);

struct WorkingPlane {
  double distance_m = 0.0;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // frame coordinates: the optical axis at the distance
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // the line camera's optical axis
  Eigen::Vector3d along = Eigen::Vector3d::UnitY();   // the line camera's Y axis (along the sensor line)
  Eigen::Vector3d across = Eigen::Vector3d::UnitX();  // the view plane's normal
};
WorkingPlane working_plane(const LineScanCamera& reference, double distance_m);

// Where sensor pixel v of `camera` meets `plane`: (along, across) in metres from the plane's origin.
Expected<Eigen::Vector2d> point_on_plane(const LineScanCamera& camera, const WorkingPlane& plane, double v);

// d point_on_plane / d parameters (2 x names.size()), by central differences with the given steps.
Expected<Eigen::MatrixXd> point_on_plane_jacobian(const LineScanCamera& camera, const std::vector<std::string>& names,
                                                  const Eigen::VectorXd& steps, const WorkingPlane& plane, double v);

struct SensorPositionError {
  double v_px = 0.0;
  double along_mm = 0.0;   // standard deviations
  double across_mm = 0.0;
  double radius_mm = 0.0;  // sqrt(along^2 + across^2)
};

struct PositionErrorProfile {
  double working_distance_m = 0.0;
  std::vector<SensorPositionError> points;  // along the whole sensor
  double worst_mm = std::numeric_limits<double>::infinity();
  double worst_v_px = 0.0;
  // Against a target: whether every point is within it.
  bool meets(double target_mm) const { return worst_mm <= target_mm; }
};

// The position error along the whole sensor, from `covariance` (names as rig_parameters.h) at
// `camera`. Fails when the covariance is not valid or a pixel's ray misses the plane.
Expected<PositionErrorProfile> position_error_profile(const LineScanCamera& camera, const ParameterCovariance& covariance,
                                                      double working_distance_m, int samples = kProfileSamples);

// How close each part of the sensor came to a target: the worst position error in the low-v
// third, the middle third and the high-v third of `profile`, each against target_mm, in one line
// ("low-v end 0.081 mm (1.05 x target), middle ...").
std::string sensor_parts_text(const PositionErrorProfile& profile, double target_mm);

// A calibration's own position error against the user's target (its covariance propagated along
// the whole sensor): what `lscal calibrate` reports when the rig file or --target-mm states one.
struct AccuracyReport {
  AccuracyTarget target;
  PositionErrorProfile profile;
  int within = 0;  // sensor positions within the target
  bool met = false;
  std::string summary;
};
Expected<AccuracyReport> accuracy_against_target(const LineScanCamera& camera, const ParameterCovariance& covariance,
                                                 const AccuracyTarget& target);

}  // namespace lscal

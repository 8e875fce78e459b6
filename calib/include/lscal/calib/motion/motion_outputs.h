// What a user reads off a motion calibration (issue 13, deliverable 3): the pixel sizes of the scan
// on the target plane, the shear of the motion, and the line rate (time clock) or encoder divider
// that gives square pixels. Each with its standard deviation, propagated from the estimator's
// covariance (first order, numeric derivatives of each output with respect to the parameters).
//
// Definitions, at sensor coordinate v (default v0) on the calibrated target plane:
//   along-track pixel size   |d(X, Y)/du| at fixed v: target travel between two lines (mm per line)
//   across-track pixel size  |d(X, Y)/dv| at fixed u (mm per px)
// (the columns of the inverse of scan_jacobian, scan_model.h); at a stated working distance W the
// across-track size is W / (dv/ds) at v, on the plane Z = W of the line frame.
//   shear angle              between V and the view-plane normal (the line frame's X axis), degrees
//   square pixels            time clock: the line rate at which the along-track size at `speed`
//                            equals the across-track size: rate = speed * along / (|V| * across);
//                            encoder clock: divider = across * |V| / (along * metres_per_tick),
//                            and the nearest integer >= 1.
#pragma once

#include <cmath>
#include <limits>
#include <string>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/model/scan_model.h"
#include "lscal/calib/motion/motion_calibration.h"

namespace lscal {

struct Quantity {
  double value = std::numeric_limits<double>::quiet_NaN();
  double sigma = std::numeric_limits<double>::quiet_NaN();  // NaN without covariance
  std::string unit;
};

struct MotionOutputsOptions {
  double v_px = std::numeric_limits<double>::quiet_NaN();  // sensor coordinate; NaN: intrinsics.v0
  double working_distance_m = 0.0;                          // 0: across-track at distance not given
  LineClock clock;      // the clock whose setting gives square pixels (kTime needs speed_m_per_s)
  double speed_m_per_s = 0.0;  // kTime: the transport speed the user will run at

  Status check() const;
};

struct MotionOutputs {
  Quantity speed_mm_per_line;           // |V|
  Quantity velocity_mm_per_line[3];     // V_x, V_y, V_z
  Quantity along_track_mm_per_line;     // on the target plane at v
  Quantity along_track_mm_per_tick;     // kEncoder: along_track_mm_per_line / the clock's encoder_divider (NaN for kTime)
  Quantity across_track_mm_per_px;      // on the target plane at v
  Quantity across_track_at_distance_mm_per_px;  // at working_distance_m (NaN when not given)
  Quantity shear_deg;
  Quantity square_pixel_line_rate_hz;   // kTime
  Quantity square_pixel_encoder_divider;  // kEncoder, real-valued
  int encoder_divider = 0;              // kEncoder: rounded, >= 1
  double encoder_aspect = std::numeric_limits<double>::quiet_NaN();  // along / across with that divider
};

// The target point seen at scan position (u, v) and the covariance of its position on the target
// plane (m^2) from the calibration's covariance (every parameter it holds: V, the pose, and f, v0, k
// when refined), first order: position_covariance_at_scan (rectification.h), what a metric
// rectification's sigma map shows. Without covariance the covariance is zero.
struct TargetPoint {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // metres
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
};
Expected<TargetPoint> scan_to_target_with_covariance(const MotionCalibration& calibration, const Eigen::Vector2d& scan_uv);

// The calibration and its outputs in lines a person reads (V +- sigma in mm per line, the shear,
// pixel sizes, the square-pixel setting).
std::string motion_summary_text(const MotionCalibration& calibration, const MotionOutputs& outputs,
                                const MotionOutputsOptions& options);

// From a calibration with its geometry and covariance (MotionCalibration order; the intrinsics'
// entries only when the calibration refined them).
Expected<MotionOutputs> motion_outputs(const MotionCalibration& calibration, const MotionOutputsOptions& options);

}  // namespace lscal

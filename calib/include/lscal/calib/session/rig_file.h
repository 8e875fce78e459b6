// The rig file (YAML): what is known about a line-scan + frame camera rig before and after
// calibration. Every key names its unit (_px, _m, _rad, _us) and every model is named, so a person
// can read and edit it; keys are stable across versions (docs/session-format.md, "Rig file").
//
//   format: lscal-rig
//   format_version: 1
//   rig_id: bench-rig-1
//   frame_camera:
//     id: v4l2:/dev/video0                  # optional
//     model: opencv                          # pinhole + OpenCV distortion
//     image_width_px: 1600
//     image_height_px: 1200
//     fx_px: 3000.0  fy_px: 3000.0  cx_px: 800.0  cy_px: 600.0
//     distortion: {k1: 0, k2: 0, p1: 0, p2: 0, k3: 0}   # optional k4 k5 k6 (rational model)
//   line_camera:
//     id: aravis:Basler-123                  # optional
//     sensor_pixels: 2048
//     pixel_pitch_um: 7.0                    # optional
//     l1_end: low_v                          # optional: the sensor end that sees feature line L1 (low_v | high_v)
//     nominal: {f_px: 5000, v0_px: 1024}     # optional, from the lens and sensor data sheets
//   calibration:                             # optional: the result of `lscal calibrate`
//     f_px, v0_px, distortion_model, k: [k0, k1, k2, k3],
//     line_from_frame: {rotation_vector_rad: [..], translation_m: [..]},
//     f_stddev_px, v0_stddev_px, session, calibrated_utc,
//     covariance: {parameters: [f, v0, .., t3], units: [px, px, .., m], matrix: !!opencv-matrix},
//     noise_variance_factors: {edges, markers}
//     noise_redundancy: {edges, markers}     # degrees of freedom of each factor; 0 or absent: exact
//   accuracy: {position_mm: 0.1, working_distance_m: 1.0}   # optional: what the user needs
//   motion:                                  # optional: the result of a motion calibration (issue 13)
//     estimator: joint                       # joint | frames-only | closed-form
//     velocity_m_per_line: [vx, vy, vz]      # V, line frame
//     line_from_target: {rotation_vector_rad: [..], translation_m: [..]}   # the target's pose at line 0
//     clock: {kind: time, line_rate_hz: 5000}   # optional; or {kind: encoder, metres_per_tick, encoder_divider}
//     session, calibrated_utc,                # optional
//     covariance: {parameters: [V_x, V_y, V_z, r1, r2, r3, t1, t2, t3], units: [m/line, .., m], matrix: !!opencv-matrix}
//
// The file opens with a YAML directive and quotes its free text, so that cv::FileStorage (and
// Python's cv2.FileStorage) read it too: fs["calibration"]["covariance"]["matrix"] is a cv::Mat.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/estimate/calibration_result.h"
#include "lscal/calib/estimate/view_plane_accuracy.h"
#include "lscal/calib/model/frame_camera.h"
#include "lscal/calib/model/line_camera.h"
#include "lscal/calib/model/scan_model.h"
#include "lscal/calib/motion/motion_calibration.h"

namespace lscal {

inline constexpr const char* kRigFormatName = "lscal-rig";
inline constexpr int kRigFormatVersion = 1;

struct RigCalibration {
  LineScanCamera camera;  // intrinsics (sensor_pixels from the rig) and line_from_frame
  double f_stddev_px = 0.0;
  double v0_stddev_px = 0.0;
  std::string session;         // where it came from (session directory name)
  std::string calibrated_utc;  // ISO 8601
  // The joint covariance of every calibrated parameter (names and units of rig_parameters.h; the
  // values are those above). covariance.valid is false in a rig file written before lscal stored
  // it: verification then says what it cannot test.
  ParameterCovariance covariance;
  // The calibration's estimated noise per observation group (estimated / stated variance), which
  // verification applies to new poses of the same rig.
  double edge_variance_factor = 1.0;
  double marker_variance_factor = 1.0;
  // The redundancy each factor was estimated with (its degrees of freedom); verification refers
  // its tests to F distributions with it. 0: the factor is exact (stated noise, trusted).
  double edge_redundancy = 0.0;
  double marker_redundancy = 0.0;
};

// A motion calibration (motion/motion_calibration.h) as the rig file keeps it.
struct RigMotion {
  std::string estimator;  // "joint", "frames-only", "closed-form"
  Eigen::Vector3d velocity_m_per_line = Eigen::Vector3d::Zero();
  Rigid3d line_from_target;  // the target's pose at line 0
  std::optional<LineClock> clock;
  std::string session;
  std::string calibrated_utc;
  // MotionCalibration's parameter order, names and units; empty matrix when not stored.
  std::vector<std::string> covariance_names;
  std::vector<std::string> covariance_units;
  Eigen::MatrixXd covariance;
};

// The rig file's view of a motion calibration, and back (with the rig's line intrinsics).
RigMotion rig_motion(const MotionCalibration& calibration);
MotionCalibration motion_calibration(const RigMotion& motion, const LineScanIntrinsics& intrinsics);

struct RigFile {
  std::string rig_id;
  FrameCamera frame_camera;
  std::string frame_camera_id;
  int line_sensor_pixels = 0;
  double line_pixel_pitch_um = 0.0;  // 0 = unknown
  std::string line_camera_id;
  // Which end of the line sensor sees feature line L1 (the rig's geometry decides it; the profile
  // reads the same both ways): line_camera.l1_end, low_v (default) or high_v.
  bool l1_at_high_v = false;
  std::optional<double> nominal_f_px;
  std::optional<double> nominal_v0_px;
  std::optional<RigCalibration> calibration;
  // The accuracy the user needs (guidance keeps advising poses until it is reached).
  std::optional<AccuracyTarget> accuracy;
  std::optional<RigMotion> motion;

  Status check() const;
};

// The static calibration of a calibrated rig as the estimators take it (camera: intrinsics with the
// rig's sensor_pixels, line_from_frame; frame_camera); an error when the rig has no calibration.
Expected<CalibrationState> static_calibration(const RigFile& rig);

// Errors name the file (source_name) and the key, e.g. "rig.yaml: frame_camera.fx_px: missing".
Expected<RigFile> parse_rig_yaml(const std::string& text, const std::string& source_name);
Expected<RigFile> load_rig_file(const std::string& path);
std::string rig_to_yaml(const RigFile& rig);

}  // namespace lscal

// What `lscal calibrate` writes into a session: result.yaml (OpenCV FileStorage YAML, so
// cv::FileStorage / Python cv2.FileStorage read it) and result.json (the full record), both from
// one SessionResult, plus the quality checks that decide the exit code and the plain-language
// warnings shown in the report.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/core/limits.h"
#include "lscal/calib/estimate/guidance.h"
#include "lscal/calib/model/observations.h"
#include "lscal/calib/session/rig_file.h"
#include "lscal/calib/estimate/view_rejection.h"

namespace lscal {

inline constexpr const char* kResultFormatName = "lscal-result";
inline constexpr int kResultFormatVersion = 1;

// A calibration passes when all of these hold; otherwise the outputs are still written, marked failed.
struct QualityOptions {
  int min_accepted_views = 3;
  double max_variance_factor = 25.0;    // chi2 / dof; 25 = residuals 5x the stated noise
  double max_sigma_f_relative = 0.01;   // sigma(f) / f
  double max_sigma_v0_px = 25.0;
  // The allowed values, for check() and every reader of these options (lscald's quality.*).
  static constexpr Limits kMinAcceptedViewsLimits = Limits::closed(2, 1000);
  static constexpr Limits kMaxVarianceFactorLimits = Limits::above(0, 1e9);
  static constexpr Limits kMaxSigmaFRelativeLimits = Limits::above(0, 1);
  static constexpr Limits kMaxSigmaV0PxLimits = Limits::above(0, 1e6);
  Status check() const;
};

struct QualityCheck {
  std::string name;
  bool passed = false;
  std::string detail;
};

// Where a pose put the pattern relative to the line-scan camera (for coverage plots and warnings).
struct PoseGeometry {
  std::string view_id;
  bool accepted = true;
  double tilt_deg = 0.0;   // angle between the pattern normal and the line camera's optical axis
  double depth_m = 0.0;    // pattern centre, along the line camera's optical axis
  double v_min = 0.0, v_max = 0.0;  // span of the edges on the sensor, pixels
  std::vector<int> missing_markers;  // pattern markers the frame image did not show (hidden, out of view)
};

struct SessionResult {
  std::string session;           // session directory name
  std::string rig_id;
  std::string software_version;
  std::string created_utc;
  int num_poses = 0;             // in the session
  RobustCalibration calibration;
  std::vector<PoseGeometry> geometry;
  std::vector<QualityCheck> quality;
  bool quality_passed = false;
  std::vector<std::string> warnings;
  std::optional<Guidance> guidance;
  // With the user's accuracy (the rig file's `accuracy` or `lscal calibrate --target-mm`): the
  // calibration's own position error on the view plane along the sensor against it.
  std::optional<AccuracyReport> accuracy;
};

// Geometry of every input view: accepted views from the result's poses, rejected ones from PnP
// (views whose markers do not give a pose are left out).
std::vector<PoseGeometry> pose_geometry(const CalibrationInput& input, const RobustCalibration& calibration);
std::vector<QualityCheck> check_quality(const RobustCalibration& calibration, const QualityOptions& options);
std::vector<std::string> plain_language_warnings(const RobustCalibration& calibration,
                                                 const std::vector<PoseGeometry>& geometry);

nlohmann::json result_to_json(const SessionResult& result);
std::string result_to_opencv_yaml(const SessionResult& result);
// result.yaml and result.json into `directory`, each written atomically.
Status write_result_files(const std::filesystem::path& directory, const SessionResult& result);

// The line camera calibration of a result, as a rig file keeps it (rig_file.h).
RigCalibration rig_calibration_of(const SessionResult& result);

// Writes `rig` with `result`'s calibration to `path` atomically (temporary file, fsync, rename),
// only when the result passed its quality checks: a rig file never receives a calibration that
// failed them. `lscal calibrate --update-rig` and lscald both update rig files through this.
struct RigUpdate {
  bool updated = false;
  std::string message;  // for the operator: what was written, or why not
};
Expected<RigUpdate> update_rig_file(const std::filesystem::path& path, RigFile rig, const SessionResult& result);

}  // namespace lscal

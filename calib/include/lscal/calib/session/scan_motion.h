// The motion of one recorded scan through a static calibration, the one implementation behind
// `lscal calibrate` (each scan of the session, through the new calibration), lscald's check after
// `lscalctl scan` (through the rig file's calibration) and lscald's calibrate: the scan measured
// (scan_measurement_io.h), the frames-only and joint estimates with the noise the data show
// (calibrate_motion), the static calibration's own uncertainty added when its covariance is given
// (static_uncertainty), the outputs a person reads (motion_outputs.h), and a metric rectification
// of the scan on the target plane (rectification.h).
//
// Whether the scan was usable, in plain words: the target seen in the scan and in at least
// min_frames trigger frames, no rotation during the scan (calibrate_motion's rotation check), and a
// constant speed: the trigger poses lie on one straight line at one speed, i.e. the frame points
// are within max_frame_rms_px RMS of the frames-only constant-velocity fit (a detector's noise is
// a few hundredths of a pixel; on the paper rig a speed 1 % off over the scan moves them by about a pixel).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "lscal/calib/core/expected.h"
#include "lscal/calib/estimate/calibration_result.h"
#include "lscal/calib/motion/motion_calibration.h"
#include "lscal/calib/motion/motion_outputs.h"
#include "lscal/calib/session/report.h"
#include "lscal/calib/session/scan_directory.h"

namespace lscal {

struct ScanMotionOptions {
  MotionOptions motion;  // the stated noise; estimated from the joint fit's residuals
  // The static calibration's covariance (rig_parameters.h names): added to the joint covariance
  // (static_uncertainty) when set and valid, so that V's sigma covers the static calibration's error.
  std::optional<ParameterCovariance> static_covariance;
  int min_frames = 3;                    // trigger frames in which the target must be found
  // Constant speed: the frame points' RMS off the frames-only constant-velocity fit (px).
  double max_frame_rms_px = 0.5;
  // The rectified scan (8 or 16 bit PNG, as the scan) at rectified_pixel_mm (0: the across-track
  // pixel size at v0); empty path: none.
  std::filesystem::path rectified_image;
  double rectified_pixel_mm = 0.0;

  Status check() const;
};

struct ScanMotion {
  std::string scan_id;
  int lines = 0, lost_lines = 0, triggers = 0;
  int frames_used = 0;  // trigger frames the target was found in
  bool usable = false;  // a motion was estimated and every check passed
  std::vector<std::string> problems;  // why not usable (plain language); empty when usable
  std::vector<std::string> notes;     // the measurement's notes (frames skipped and why)
  std::optional<ReportMotion> report;  // the estimates, outputs options, rectified image (when estimated)
  std::optional<MotionOutputs> outputs;
  bool static_uncertainty_included = false;
  double frame_rms_px = 0.0;        // the frames-only fit's frame residual RMS (0 without it)
  std::string summary;              // motion_summary_text of the joint estimate
  std::string advice;               // how to move the target for the next scan
};

// Never fails: a scan without a motion says why in `problems`. `rig`: the static calibration
// (camera with the rig's sensor_pixels, frame_camera).
ScanMotion scan_motion(const ScanDirectory& scan, const CalibrationState& rig, const ScanMotionOptions& options);

}  // namespace lscal

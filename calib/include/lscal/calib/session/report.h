// report.html: one self-contained file (inline SVG and CSS, no scripts, no network) that an
// engineer reads after `lscal calibrate`: parameter table +- sigma, correlation matrix, per-view
// residual bars with the rejection threshold, edge residuals along the sensor (v), every pose's
// line profile with its detected edges, the pose set (tilt / depth coverage), quality checks,
// plain-language warnings and, when asked for, the guidance for the next pose.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lscal/calib/model/observations.h"
#include "lscal/calib/motion/motion_calibration.h"
#include "lscal/calib/motion/motion_outputs.h"
#include "lscal/calib/session/result_io.h"
#include "lscal/calib/session/verification_io.h"

namespace lscal {

struct ReportPose {
  std::string id;
  std::vector<double> profile;        // mean line-scan profile, DN (may be empty)
  std::vector<EdgeObservation> edges;  // detected edges
  std::string measurement_error;      // non-empty when detection failed on this pose
};

// A scan's motion calibration (issue 13) as the report shows it: both estimators, their outputs with
// the options they were computed with (the clock, the speed and the working distance of the
// square-pixel setting), the noise, and the files that came of it.
struct ReportMotion {
  std::string scan;  // the scan directory
  MotionCalibration joint;
  std::optional<MotionCalibration> frames_only;
  MotionOptions options;  // the noise both were computed with
  bool noise_estimated = false;
  MotionOutputsOptions outputs;  // clock, speed, working distance, sensor coordinate
  std::string rectified_image;   // a metric rectification of the scan (empty: none)
  std::string sigma_map;         // its position-uncertainty map (empty: none)
  std::string plane_file;        // the plane file written (empty: none)
  std::string frame_pairing;     // ScanDirectory::frame_pairing_text (empty: not recorded)
};

// The "Motion" section: V +- sigma, the pixel sizes on the target plane, the shear, the line rate or
// encoder divider for square pixels, the joint and the frames-only estimate side by side, the noise
// of each observation group and the residuals, and the rectified image's path.
std::string motion_section_html(const ReportMotion& motion);
// A page of motion sections (lscal calibrate-motion --report).
std::string render_motion_report_html(const std::string& title, const std::vector<ReportMotion>& motions);

// The session's report; `motions` (the session's scans) adds one motion section each.
std::string render_report_html(const SessionResult& result, const std::vector<ReportPose>& poses,
                               const std::vector<ReportMotion>& motions = {});

// `lscal verify`'s section (verdict, both tests, every parameter's shift against its sigma, the
// poses), and the page SESSION/verification.html that holds it.
std::string verification_section_html(const VerificationResult& verification);
std::string render_verification_html(const VerificationRecord& record);

}  // namespace lscal

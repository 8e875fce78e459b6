#include "lscal/calib/session/scan_motion.h"

#include <cmath>
#include <cstdio>

#include "lscal/calib/core/fixed_decimals.h"
#include "lscal/calib/measure/image_io.h"
#include "lscal/calib/motion/rectification.h"
#include "lscal/calib/session/scan_measurement_io.h"
#include "lscal/calib/session/session_format.h"

namespace lscal {

Status ScanMotionOptions::check() const {
  if (Status s = motion.check(); !s) return s;
  if (min_frames < 2) return Error(ErrorCode::kInvalidArgument, "scan motion: min_frames must be at least 2 (V needs two trigger poses)");
  if (!(max_frame_rms_px > 0)) return Error(ErrorCode::kInvalidArgument, "scan motion: max_frame_rms_px must be > 0");
  if (!(rectified_pixel_mm >= 0)) return Error(ErrorCode::kInvalidArgument, "scan motion: rectified_pixel_mm must be >= 0 (0: the across-track pixel)");
  return Status::ok();
}

ScanMotion scan_motion(const ScanDirectory& scan, const CalibrationState& rig, const ScanMotionOptions& options) {
  ScanMotion m;
  m.scan_id = Session::scan_id(scan);
  m.lines = scan.lines;
  m.lost_lines = scan.lost_lines();
  m.triggers = static_cast<int>(scan.triggers.size());
  // How the frames were paired and at which lines (said whatever comes of the motion).
  const std::string pairing = scan.frame_pairing_text();
  if (!pairing.empty()) m.notes.push_back(pairing);
  // An encoder triggers each line at equal travel, so the belt's speed may vary; a free-running
  // camera's lines are equally spaced in time, so the speed must not.
  const bool encoder = scan.clock.kind == LineClock::Kind::kEncoder;
  const char* kHowToMove =
      encoder ? "pass the whole target through the line camera's view plane during the scan on the belt whose encoder triggers the "
                "lines (its speed may vary: the lines stay equally spaced in travel), without turning it or letting it slip on the belt, "
                "and inside the frame camera's view at every trigger"
              : "pass the whole target through the line camera's view plane during the scan, at one constant speed, without "
                "turning it, and inside the frame camera's view at every trigger";
  if (Status s = options.check(); !s) {
    m.problems.push_back(s.error().message);
    return m;
  }
  if (m.triggers < options.min_frames) {
    m.problems.push_back("the scan has " + std::to_string(m.triggers) + " trigger frame(s); the motion needs at least " +
                         std::to_string(options.min_frames) + " (record more lines or trigger more often)");
    m.advice = kHowToMove;
    return m;
  }
  auto measured = measure_scan_directory(scan, rig, options.motion);
  if (!measured) {
    m.problems.push_back("the target was not measured in the scan: " + measured.error().message);
    m.advice = std::string(kHowToMove) + "; start moving it before the scan starts and let it leave the view before the scan ends";
    return m;
  }
  m.notes.insert(m.notes.end(), measured->notes.begin(), measured->notes.end());
  m.frames_used = static_cast<int>(measured->observations.frames.size());
  if (m.frames_used < options.min_frames) {
    m.problems.push_back("the target was found in " + std::to_string(m.frames_used) + " of " + std::to_string(m.triggers) +
                         " trigger frames; at least " + std::to_string(options.min_frames) + " are needed");
    m.advice = "keep the target inside the frame camera's view while it crosses the line camera's view plane (" +
               std::string(kHowToMove) + ")";
    return m;
  }
  auto estimates = calibrate_motion(rig, measured->observations, options.motion, /*estimate_noise=*/true);
  if (!estimates || !estimates->joint.success) {
    const std::string why = estimates ? estimates->joint.message : estimates.error().message;
    m.problems.push_back("no motion: " + why);
    m.advice = why.find("rotat") != std::string::npos ? "the target turned during the scan: keep it from turning (a guide rail, "
                                                        "or a conveyor rather than a hand)"
                                                      : kHowToMove;
    return m;
  }
  ReportMotion rm;
  rm.scan = scan.dir;
  rm.frame_pairing = pairing;
  rm.joint = estimates->joint;
  rm.frames_only = estimates->frames_only;
  rm.options = estimates->options;
  rm.noise_estimated = estimates->noise_estimated;
  if (options.static_covariance && options.static_covariance->valid) {
    auto su = static_uncertainty(rig, *options.static_covariance, measured->observations, rm.options, rm.joint);
    if (su) {
      rm.joint.covariance = su->covariance;
      m.static_uncertainty_included = true;
    } else {
      m.notes.push_back("the static calibration's uncertainty was not added: " + su.error().message);
    }
  }
  rm.outputs.clock = scan.clock;
  if (scan.clock.kind == LineClock::Kind::kTime) rm.outputs.speed_m_per_s = rm.joint.geometry.velocity.norm() * scan.clock.line_rate_hz;
  auto out = motion_outputs(rm.joint, rm.outputs);
  if (!out) {
    m.problems.push_back(out.error().message);
    return m;
  }
  m.outputs = *out;
  m.summary = motion_summary_text(rm.joint, *out, rm.outputs);
  if (rm.frames_only) m.frame_rms_px = rm.frames_only->residuals.frame_rms;
  // A rotation above MotionOptions::max_rotation_deg was refused by the estimators already.
  if (m.frame_rms_px > options.max_frame_rms_px) {
    const std::string off = fixed_decimals(m.frame_rms_px, 2) + " px RMS off one constant-velocity motion (at most " +
                            fixed_decimals(options.max_frame_rms_px, 2) + ")";
    m.problems.push_back(encoder ? "the travel per encoder line was not constant: the trigger frames are " + off +
                                       "; the target slipped on the belt, or the encoder does not follow the belt"
                                 : "the speed was not constant: the trigger frames are " + off);
  }

  if (!options.rectified_image.empty()) {
    ScanGeometry g = rm.joint.geometry;
    g.intrinsics.sensor_pixels = scan.sensor_pixels;
    const double pixel_m = options.rectified_pixel_mm > 0 ? options.rectified_pixel_mm * 1e-3 : out->across_track_mm_per_px.value * 1e-3;
    auto image = read_scan_image(scan);
    auto grid = image ? scan_footprint_grid(g, image->rows, pixel_m) : Expected<MetricGrid>(image.error());
    auto map = grid ? build_rectification_map(g, *grid) : Expected<RectificationMap>(grid.error());
    Status written = map ? write_image(options.rectified_image.string(), rectify_scan(*image, *map)) : Status(map.error());
    if (written) rm.rectified_image = options.rectified_image.string();
    else m.notes.push_back("no rectified image: " + written.error().message);
  }

  // How to move the target next time: the speed at which this line rate gives square pixels.
  const double along = out->along_track_mm_per_line.value, across = out->across_track_mm_per_px.value;
  if (m.problems.empty()) {
    m.usable = true;
    m.advice = "usable: " + fixed_decimals(along, 4) + " mm per line along the track";
    if (encoder && std::isfinite(out->along_track_mm_per_tick.value))
      m.advice += " (" + fixed_decimals(out->along_track_mm_per_tick.value, 5) + " mm per encoder pulse, " +
                  std::to_string(scan.clock.encoder_divider) + " pulses per line, whatever the belt's speed)";
    m.advice += ", " + fixed_decimals(across, 4) + " mm per pixel across";
    if (encoder && out->encoder_divider > 0)
      m.advice += "; square pixels with encoder divider " + std::to_string(out->encoder_divider) + " (along/across " +
                  fixed_decimals(out->encoder_aspect, 3) + " with it)";
    if (scan.clock.kind == LineClock::Kind::kTime && along > 0 && std::isfinite(out->square_pixel_line_rate_hz.value))
      m.advice += "; square pixels at " + fixed_decimals(out->square_pixel_line_rate_hz.value, 0) + " lines/s at this speed (" +
                  fixed_decimals(rm.outputs.speed_m_per_s, 3) + " m/s), or at " + fixed_decimals(rm.outputs.speed_m_per_s * across / along, 3) +
                  " m/s at this line rate";
  } else if (m.advice.empty()) {
    m.advice = kHowToMove;
  }
  m.report = std::move(rm);
  return m;
}

}  // namespace lscal

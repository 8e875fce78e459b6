// lscal calibrate-motion: the motion of a scan (V, the target's pose at line 0) from a scan
// directory and a calibrated rig; prints V ± sigma and what follows from it, writes the plane file.
#include <cmath>
#include <filesystem>
#include <optional>
#include <vector>
#include <cstdio>
#include <iostream>

#include "args.h"
#include "commands.h"
#include "exit_codes.h"
#include "lscal/calib/core/file_io.h"
#include "lscal/calib/motion/motion_calibration.h"
#include "lscal/calib/motion/motion_outputs.h"
#include "lscal/calib/session/report.h"
#include "lscal/calib/session/rig_file.h"
#include "lscal/calib/session/scan_directory.h"
#include "lscal/calib/session/scan_measurement_io.h"
#include "lscal/calib/session/scan_plane.h"
#include "lscal/calib/session/session_reader.h"

namespace lscal::cli {

namespace {
const char* kCalibrateMotionHelp = R"(usage: lscal calibrate-motion DIR --rig RIG [--out PLANE] [options]
       lscal calibrate-motion SESSION [--scan ID] [--rig RIG] [options]

The motion of the target in a scan directory DIR (docs/scan-format.md; lscal render --scan writes
one), or in each scan a rig recorded into SESSION (docs/session-format.md, "Scans"), relative to a rig calibrated by lscal calibrate (RIG holds the line-scan intrinsics,
line_from_frame and the frame camera): chessboard corners in the scan and in the frames at the
trigger lines (or, for lscal's triangle pattern, its 2n edges in every scan row and its markers in
the frames), the frames-only estimate (the target pose at every trigger through the static
calibration, V by least squares) and the joint maximum-likelihood estimate (V, the pose at line 0,
optionally the line-scan intrinsics) with covariance. Prints V +- sigma, the pixel sizes on the
target plane, the shear of the motion, and the line rate (or encoder divider) for square pixels.

options:
  --rig RIG             the rig file (its calibration section is used; required for DIR, default
                        for SESSION the session's rig.yaml, which lscal calibrate --update-rig fills)
  --scan ID             SESSION: only the scan scans/ID (required with --out when it holds several)
  --out PLANE           write the plane file of the joint estimate (lscal rectify --plane)
  --report HTML         write the motion report (both estimates, pixel sizes, shear, square-pixel
                        setting, noise; one self-contained page)
  --update-rig          store the joint estimate in RIG's motion section (rewrites RIG)
  --refine-intrinsics   the joint estimate also refines f, v0 and the free k
  --speed M_S           transport speed for the square-pixel line rate (default: |V| x the scan's
                        line rate, the speed the scan was taken at)
  --working-distance M  also give the across-track pixel size at this distance
  --scan-sigma PX       scan corner noise, per coordinate (default 0.1)
  --frame-sigma PX      frame corner noise, per coordinate (default 0.2)
  --stated-noise        keep these as the noise; by default they only start the fit, and each
                        group's noise is then estimated from the joint fit's residuals
  --static-uncertainty  add the static calibration's own uncertainty (RIG's covariance of f, v0,
                        k, line_from_frame and the frame camera) to the joint estimate's sigmas,
                        the plane file's covariance and so the rectification's sigma map; by
                        default they are conditional on the static calibration
)";

void print_quantity(const char* name, const Quantity& q, double scale, const char* unit, int digits) {
  if (!std::isfinite(q.value)) return;
  std::printf("  %-34s %.*f", name, digits, q.value * scale);
  // Two significant digits: a sigma can be far below the value's last printed digit.
  if (std::isfinite(q.sigma)) std::printf(" +- %.2g", q.sigma * scale);
  std::printf(" %s\n", unit);
}

void print_result(const MotionCalibration& m, const MotionOutputsOptions& oo, const LineClock& clock) {
  std::printf("%s: %s (%s, %d iterations, chi2/dof %.3g)\n", m.estimator.c_str(), m.success ? "ok" : "FAILED", m.message.c_str(),
              m.iterations, m.degrees_of_freedom > 0 ? m.chi2 / m.degrees_of_freedom : 0.0);
  auto out = motion_outputs(m, oo);
  if (!out) {
    std::printf("  outputs: %s\n", out.error().message.c_str());
    return;
  }
  const char* axis[3] = {"V_x", "V_y", "V_z"};
  for (int i = 0; i < 3; ++i) print_quantity((std::string(axis[i]) + " (mm/line)").c_str(), out->velocity_mm_per_line[i], 1, "mm/line", 6);
  print_quantity("|V|", out->speed_mm_per_line, 1, "mm/line", 6);
  print_quantity("along-track pixel on the target", out->along_track_mm_per_line, 1, "mm/line", 6);
  print_quantity("across-track pixel on the target", out->across_track_mm_per_px, 1, "mm/px", 6);
  print_quantity("across-track at the working distance", out->across_track_at_distance_mm_per_px, 1, "mm/px", 6);
  print_quantity("shear (V vs view-plane normal)", out->shear_deg, 1, "deg", 4);
  if (clock.kind == LineClock::Kind::kTime) {
    print_quantity("line rate for square pixels", out->square_pixel_line_rate_hz, 1, "Hz", 1);
  } else {
    print_quantity("along-track per encoder pulse", out->along_track_mm_per_tick, 1, "mm/pulse", 7);
    print_quantity("encoder divider for square pixels", out->square_pixel_encoder_divider, 1, "ticks/line", 3);
    std::printf("  %-34s %d (along/across %.4f)\n", "set the encoder divider to", out->encoder_divider, out->encoder_aspect);
  }
  if (!m.residuals.edges.empty())
    std::printf("  residuals: scan edges %.3f px, frames %.3f px RMS\n", m.residuals.edge_rms, m.residuals.frame_rms);
  else
    std::printf("  residuals: scan %.3f px, frames %.3f px RMS\n", m.residuals.scan_rms, m.residuals.frame_rms);
}
}  // namespace

int run_calibrate_motion(const Argv& argv) {
  auto args = Args::parse(argv, {"help", "refine-intrinsics", "update-rig", "stated-noise", "static-uncertainty"},
                          {"rig", "out", "report", "speed", "working-distance", "scan-sigma", "frame-sigma", "scan"});
  if (!args) return report_error("calibrate-motion", args.error());
  if (args->flag("help")) {
    std::cout << kCalibrateMotionHelp;
    return kExitOk;
  }
  if (args->positional().size() != 1)
    return report_error("calibrate-motion", Error(ErrorCode::kInvalidArgument, "give one scan directory (lscal calibrate-motion DIR --rig RIG)"));
  const std::string dir = args->positional()[0];
  // A session: its scans, and its rig file unless --rig says otherwise.
  std::vector<ScanDirectory> scans;
  std::optional<std::string> rig_path = args->get("rig");
  if (std::filesystem::is_regular_file(std::filesystem::path(dir) / kSessionManifestFile)) {
    auto session = load_session(dir, SessionLoadOptions{.check_images = false, .skip_bad_poses = true});
    if (!session) return report_error("calibrate-motion", session.error());
    for (const std::string& w : session->warnings)
      if (w.starts_with("scan ")) std::printf("warning: %s\n", w.c_str());
    const auto only = args->get("scan");
    for (ScanDirectory& sc : session->scans)
      if (!only || Session::scan_id(sc) == *only) scans.push_back(std::move(sc));
    if (scans.empty())
      return report_error("calibrate-motion", Error(ErrorCode::kInvalidArgument,
                                                    only ? dir + ": no scan '" + *only + "' in scans/ (lscalctl scan records one)"
                                                         : dir + ": the session holds no scan (lscalctl scan records one)"));
    if (!rig_path) rig_path = session->path_of(session->manifest.rig_file).string();
  } else {
    if (args->get("scan"))
      return report_error("calibrate-motion", Error(ErrorCode::kInvalidArgument, "--scan ID: " + dir + " is not a session"));
    auto scan = load_scan_directory(dir);
    if (!scan) return report_error("calibrate-motion", scan.error());
    scans.push_back(std::move(*scan));
  }
  if (!rig_path) return report_error("calibrate-motion", Error(ErrorCode::kInvalidArgument, "--rig RIG is required (the calibrated rig file)"));
  if (scans.size() > 1 && (args->get("out") || args->flag("update-rig")))
    return report_error("calibrate-motion", Error(ErrorCode::kInvalidArgument, "--out and --update-rig take one scan: choose it with --scan ID"));
  auto rig = load_rig_file(*rig_path);
  if (!rig) return report_error("calibrate-motion", rig.error());
  if (!rig->calibration)
    return report_error("calibrate-motion", Error(ErrorCode::kInvalidArgument,
                                                  *rig_path + ": calibration: missing (calibrate the rig first: lscal calibrate SESSION --rig RIG)"));
  const bool with_static = args->flag("static-uncertainty");
  if (with_static && !rig->calibration->covariance.valid)
    return report_error("calibrate-motion", Error(ErrorCode::kInvalidArgument,
                                                  *rig_path + ": calibration: covariance: missing, so --static-uncertainty has nothing "
                                                              "to add (write the rig with lscal calibrate SESSION --rig-out RIG)"));
  MotionOptions mo;
  mo.refine_line_intrinsics = args->flag("refine-intrinsics");
  auto scan_sigma = args->number("scan-sigma", mo.scan_sigma_px);
  auto frame_sigma = args->number("frame-sigma", mo.frame_sigma_px);
  auto speed = args->number("speed", -1);
  auto wd = args->number("working-distance", 0);
  for (const auto* e : {&scan_sigma, &frame_sigma, &speed, &wd})
    if (!*e) return report_error("calibrate-motion", e->error());
  mo.scan_sigma_px = *scan_sigma, mo.frame_sigma_px = *frame_sigma;
  if (Status s = mo.check(); !s) return report_error("calibrate-motion", s.error());

  CalibrationState state;
  state.camera = rig->calibration->camera;
  state.camera.intrinsics.sensor_pixels = rig->line_sensor_pixels;
  state.frame_camera = rig->frame_camera;
  std::vector<ReportMotion> reports;
  for (const ScanDirectory& sc : scans) {
    const ScanDirectory* scan = &sc;
    const std::string name = scans.size() > 1 || scan->recorded() ? scan->dir : dir;
    if (scan->recorded())
      std::printf("%s: %d lines (%zu chunks, %d lost), %zu frames, recording %s\n", name.c_str(), scan->lines, scan->chunks.size(),
                  scan->lost_lines(), scan->triggers.size(), scan->ended ? scan->end_status.c_str() : "interrupted");
    auto measured = measure_scan_directory(*scan, state, mo);
    if (!measured) return report_error("calibrate-motion", measured.error());
    if (scan->target == ScanTargetKind::kPattern)
      std::printf("%s: %zu pattern edges in %d rows, %zu frames\n", name.c_str(), measured->observations.edge_points.size(),
                  measured->edge_rows, measured->observations.frames.size());
    else
      std::printf("%s: %zu scan corners, %zu frames\n", name.c_str(), measured->observations.scan_points.size(),
                  measured->observations.frames.size());
    for (const auto& n : measured->notes) std::printf("  %s\n", n.c_str());

    MotionOutputsOptions oo;
    oo.clock = scan->clock;
    oo.working_distance_m = *wd;
    auto estimates = calibrate_motion(state, measured->observations, mo, !args->flag("stated-noise"));
    if (!estimates) return report_error("calibrate-motion", estimates.error());
    const std::optional<MotionCalibration>& frames_only = estimates->frames_only;
    const MotionCalibration* joint = &estimates->joint;
    const MotionOptions& used = estimates->options;
    if (with_static && joint->success) {
      auto su = static_uncertainty(state, rig->calibration->covariance, measured->observations, used, *joint);
      if (!su) return report_error("calibrate-motion", su.error());
      estimates->joint.covariance = su->covariance;
      std::printf("joint sigmas include the static calibration's uncertainty (%zu parameters: sigma(V_x) %.2g -> %.2g mm/line)\n",
                  su->parameters.size(), 1e3 * std::sqrt(std::max(0.0, (su->covariance - su->added)(0, 0))),
                  1e3 * std::sqrt(su->covariance(0, 0)));
    }
    std::printf("noise %s: %s %.4f px, frame points %.4f px per coordinate\n",
                estimates->noise_estimated ? "estimated from the joint fit's residuals" : "as stated",
                scan->target == ScanTargetKind::kPattern ? "scan edges" : "scan corners",
                scan->target == ScanTargetKind::kPattern ? used.edge_sigma_px : used.scan_sigma_px, used.frame_sigma_px);
    const double line_speed = joint->geometry.velocity.norm();
    oo.speed_m_per_s = *speed >= 0 ? *speed : (scan->clock.kind == LineClock::Kind::kTime ? line_speed * scan->clock.line_rate_hz : 0.0);
    if (scan->clock.kind == LineClock::Kind::kTime)
      std::printf("square pixels at %.4f m/s (%s)\n", oo.speed_m_per_s, *speed >= 0 ? "--speed" : "the scan's speed: |V| x its line rate");
    if (frames_only) print_result(*frames_only, oo, scan->clock);
    print_result(*joint, oo, scan->clock);
    if (!joint->success) return report_error("calibrate-motion", Error(ErrorCode::kNotConverged, "joint: " + joint->message));
    if (const auto out = args->get("out")) {
      ScanPlane plane;
      plane.estimator = joint->estimator;
      plane.scan_lines = scan->lines;
      plane.geometry = joint->geometry;
      plane.geometry.intrinsics.sensor_pixels = scan->sensor_pixels;
      plane.parameter_names = joint->parameter_names;
      plane.parameter_units = joint->parameter_units;
      plane.covariance = joint->covariance;
      if (Status s = write_file_atomically(*out, scan_plane_to_yaml(plane)); !s) return report_error("calibrate-motion", s.error());
      std::printf("wrote %s (the plane file: lscal rectify SCAN --rig RIG --plane %s)\n", out->c_str(), out->c_str());
    }
    if (args->get("report")) {
      ReportMotion rm;
      rm.scan = scan->dir.empty() ? dir : scan->dir;
      rm.frame_pairing = scan->frame_pairing_text();
      rm.joint = *joint;
      rm.frames_only = frames_only;
      rm.options = used;
      rm.noise_estimated = estimates->noise_estimated;
      rm.outputs = oo;
      if (const auto out = args->get("out")) rm.plane_file = *out;
      reports.push_back(std::move(rm));
    }
    if (args->flag("update-rig")) {
      RigFile updated = *rig;
      RigMotion motion = rig_motion(*joint);
      motion.clock = scan->clock;
      motion.session = scan->dir;
      updated.motion = motion;
      if (Status s = updated.check(); !s) return report_error("calibrate-motion", s.error().with_context(*rig_path));
      if (Status s = write_file_atomically(*rig_path, rig_to_yaml(updated)); !s) return report_error("calibrate-motion", s.error());
      std::printf("wrote the motion section of %s\n", rig_path->c_str());
    }
  }
  if (const auto report = args->get("report")) {
    if (Status s = write_file_atomically(*report, render_motion_report_html(dir, reports)); !s)
      return report_error("calibrate-motion", s.error());
    std::printf("wrote %s\n", report->c_str());
  }
  return kExitOk;
}

}  // namespace lscal::cli

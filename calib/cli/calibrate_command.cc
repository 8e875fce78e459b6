// lscal calibrate: a recorded session -> result.yaml, result.json, report.html in the session.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <optional>

#include "args.h"
#include "commands.h"
#include "exit_codes.h"
#include "session_detections.h"
#include "lscal/calib/estimate/guidance.h"
#include "lscal/calib/motion/motion_calibration.h"
#include "lscal/calib/motion/motion_outputs.h"
#include "lscal/calib/session/scan_motion.h"
#include "lscal/calib/session/pose_measurement.h"
#include "lscal/calib/session/report.h"
#include "lscal/calib/session/result_io.h"
#include "lscal/calib/session/rig_file.h"
#include "lscal/calib/session/session.h"
#include "lscal/calib/estimate/variance_components.h"
#include "lscal/calib/estimate/view_rejection.h"

namespace lscal::cli {

namespace {

namespace fs = std::filesystem;

const char* kCalibrateHelp = R"(usage: lscal calibrate SESSION [options]

Measures every pose of a recorded session (docs/session-format.md), caches the detections in
SESSION/cache/ (a re-run with other calibration options does not detect again), drops bad views
(robust fit + per-view chi-square test; each one is listed with its reason), calibrates, and writes
SESSION/result.yaml (OpenCV FileStorage), SESSION/result.json and SESSION/report.html.

options:
  --estimator NAME       mle (default: joint maximum likelihood, distortion model selected) or paper
  --advise               also predict sigma(f), sigma(v0) and suggest the next pose to record
  --target-f-rel X       guidance: sigma(f)/f at which the session is enough (default 2e-4)
  --target-v0 PX         guidance: sigma(v0) at which the session is enough (default 0.5 px)
  --target-mm MM         the accuracy needed: the 1-sigma position error on the view plane at the
                         working distance, at every sensor position (default: the rig file's
                         accuracy.position_mm). The result says how close each part of the sensor
                         came; with --advise the guidance advises poses until it is met (the
                         sigma targets are then not used)
  --working-distance M   the distance of that plane along the line camera's optical axis (default:
                         the rig file's accuracy.working_distance_m, else 1 m)
  --alpha P              per-view rejection test level (default 1e-4)
  --min-views N          quality: fewest views a calibration may use (default 3)
  --max-sigma-f-rel X    quality: largest acceptable sigma(f)/f (default 0.01)
  --max-sigma-v0 PX      quality: largest acceptable sigma(v0) (default 25 px)
  --l1-at-high-v         the sensor's high-v end sees feature line L1 (default: the rig file's
                         line_camera.l1_end, low_v when absent)
  --require-all-markers  a frame image missing a marker fails detection (default: a pose with at
                         least four unambiguously identified markers is used; the missing ones are named)
  --stated-noise         trust the detectors' stated noise (default: estimate each group's noise,
                         edges and markers, from the residuals, and test the distortion terms with it)
  --redetect             ignore cached detections
  --update-rig           write the line camera calibration into the session's rig file
                         (SESSION/rig.yaml), only if the result passes its quality checks
  --rig-out FILE         the same into FILE: an existing rig file of the same rig (rig_id and
                         line sensor size must match) keeps everything but its calibration; a new
                         one is the session's rig file plus the calibration
  --quiet                print only errors

exit codes: 0 calibrated and passed its quality checks; 2 bad input (unreadable or invalid
session, bad options); 3 the calibration failed its quality checks or could not be computed
(results are still written when it ran); 1 internal error.
)";

}  // namespace

int run_calibrate(const Argv& argv) {
  auto args = Args::parse(argv, {"advise", "redetect", "quiet", "help", "l1-at-high-v", "update-rig", "stated-noise", "require-all-markers"},
                          {"estimator", "target-f-rel", "target-v0", "target-mm", "working-distance", "alpha", "min-views", "max-sigma-f-rel", "max-sigma-v0",
                           "rig-out"});
  if (!args) return report_error("calibrate", args.error());
  if (args->flag("help")) {
    std::cout << kCalibrateHelp;
    return kExitOk;
  }
  if (args->positional().size() != 1) {
    std::cerr << kCalibrateHelp;
    return kExitBadInput;
  }
  const bool quiet = args->flag("quiet");
  CalibrationOptions options;
  auto estimator = parse_estimator(args->get_or("estimator", "mle"));
  if (!estimator || *estimator == Estimator::kClosedForm)
    return report_error("calibrate", Error(ErrorCode::kInvalidArgument, "--estimator: must be mle or paper"));
  options.estimator = *estimator;
  options.estimate_noise = !args->flag("stated-noise");
  ViewRejectionOptions rejection;
  QualityOptions quality;
  GuidanceOptions guidance;
  auto alpha = args->number("alpha", rejection.alpha);
  auto min_views = args->integer("min-views", quality.min_accepted_views);
  auto max_f = args->number("max-sigma-f-rel", quality.max_sigma_f_relative);
  auto max_v0 = args->number("max-sigma-v0", quality.max_sigma_v0_px);
  auto target_f = args->number("target-f-rel", guidance.target_f_relative);
  auto target_v0 = args->number("target-v0", guidance.target_v0_px);
  for (const auto* e : {&alpha, &max_f, &max_v0, &target_f, &target_v0})
    if (!*e) return report_error("calibrate", e->error());
  if (!min_views) return report_error("calibrate", min_views.error());
  rejection.alpha = *alpha;
  quality.min_accepted_views = *min_views;
  rejection.min_views = std::max(2, *min_views);
  quality.max_sigma_f_relative = *max_f;
  quality.max_sigma_v0_px = *max_v0;
  guidance.target_f_relative = *target_f;
  guidance.target_v0_px = *target_v0;
  for (const Status& s : {options.check(), rejection.check(), quality.check(), guidance.check()})
    if (!s) return report_error("calibrate", s.error());

  // A damaged pose (journal line, image) is named and left out; the rest is calibrated.
  auto session = load_session(args->positional()[0], SessionLoadOptions{.check_images = true, .skip_bad_poses = true});
  if (!session) return report_error("calibrate", session.error());
  for (const auto& w : session->warnings) std::cerr << "lscal calibrate: warning: " << w << "\n";
  for (const auto& b : session->bad_poses)
    std::cerr << "lscal calibrate: warning: pose " << (b.id.empty() ? "at " + b.where : "'" + b.id + "'")
              << " left out: " << b.reason << "\n";
  // The user's accuracy: the options, else the session's rig file.
  AccuracyTarget accuracy = session->rig.accuracy ? *session->rig.accuracy : AccuracyTarget{};
  {
    auto mm = args->number("target-mm", accuracy.position_mm);
    auto distance = args->number("working-distance", accuracy.working_distance_m);
    if (!mm) return report_error("calibrate", mm.error());
    if (!distance) return report_error("calibrate", distance.error());
    accuracy.position_mm = *mm;
    accuracy.working_distance_m = *distance;
    if (Status s = accuracy.check(); !s) return report_error("calibrate", s.error().with_context("--target-mm / --working-distance"));
    guidance.accuracy = accuracy;
  }
  // The rig file to update, checked before the work so that a wrong one fails fast.
  std::optional<fs::path> rig_out;
  RigFile rig_base = session->rig;
  if (args->flag("update-rig") && args->get("rig-out"))
    return report_error("calibrate", Error(ErrorCode::kInvalidArgument, "give --update-rig or --rig-out FILE, not both"));
  if (args->flag("update-rig")) rig_out = session->path_of(session->manifest.rig_file);
  if (auto f = args->get("rig-out")) {
    rig_out = *f;
    std::error_code ec;
    if (fs::exists(*rig_out, ec)) {
      auto existing = load_rig_file(rig_out->string());
      if (!existing) return report_error("calibrate", existing.error().with_context("--rig-out"));
      if (existing->rig_id != session->rig.rig_id || existing->line_sensor_pixels != session->rig.line_sensor_pixels)
        return report_error("calibrate", Error(ErrorCode::kInvalidArgument,
                                               "--rig-out " + rig_out->string() + ": the rig file of rig '" + existing->rig_id + "' (" +
                                                   std::to_string(existing->line_sensor_pixels) + "-pixel line sensor), but the session was "
                                                   "recorded on rig '" + session->rig.rig_id + "' (" +
                                                   std::to_string(session->rig.line_sensor_pixels) + " pixels)"));
      rig_base = *existing;
    }
  }
  if (session->poses.empty())
    return report_error("calibrate", Error(ErrorCode::kInvalidArgument,
                                           session->directory.string() + ": the session has no " +
                                               (session->bad_poses.empty() ? "poses" : "usable poses (" +
                                                   std::to_string(session->bad_poses.size()) + " damaged, listed above)")));

  // Detections: from the cache, or measured and cached.
  PoseMeasurementOptions measurement;
  // The rig's geometry decides which end sees L1: the rig file says so (line_camera.l1_end).
  measurement.l1_at_high_v = args->flag("l1-at-high-v") || session->rig.l1_at_high_v;
  measurement.require_all_markers = args->flag("require-all-markers");
  auto detections = session_detections(*session, measurement, args->flag("redetect"));
  if (!detections) return report_error("calibrate", detections.error());
  if (!quiet)
    std::printf("%s: %zu poses (%d detections from the cache, %d measured, %d failed detection, %zu damaged and left out)\n",
                session->directory.string().c_str(), session->poses.size() + session->bad_poses.size(), detections->cached,
                detections->measured, detections->failed, session->bad_poses.size());

  SessionInput observed = session_input(*session, *detections);
  const CalibrationInput& input = observed.input;
  const std::vector<RejectedView>& measurement_rejections = observed.rejected;
  const std::vector<ReportPose>& report_poses = observed.report_poses;

  SessionResult result;
  result.session = session->directory.filename().string();
  if (result.session.empty()) result.session = session->directory.parent_path().filename().string();
  result.rig_id = session->manifest.rig_id;
  result.software_version = software_version();
  result.num_poses = static_cast<int>(session->poses.size() + session->bad_poses.size());
  {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    result.created_utc = buf;
  }
  if (input.views.size() < 2) {
    // Say how many poses there were and why they are gone, not "0 of 0".
    std::string why = std::to_string(result.num_poses) + " poses in the session, " + std::to_string(input.views.size()) +
                      " measured; the calibration needs at least 2 (better 5 or more)";
    if (!measurement_rejections.empty())
      why += ": " + std::to_string(measurement_rejections.size()) + " failed (first: " + measurement_rejections[0].view_id + ": " +
             measurement_rejections[0].reason + ")";
    return report_error("calibrate", Error(ErrorCode::kDegenerate, why));
  }
  auto robust = calibrate_rejecting_bad_views(input, options, rejection);
  if (!robust) {
    Error e = robust.error();
    if (!measurement_rejections.empty()) e.message += " (" + std::to_string(measurement_rejections.size()) + " poses failed detection; first: " +
                                                      measurement_rejections[0].view_id + ": " + measurement_rejections[0].reason + ")";
    if (e.code == ErrorCode::kInvalidArgument || e.code == ErrorCode::kNotFound) e.code = ErrorCode::kDegenerate;
    return report_error("calibrate", e);
  }
  result.calibration = *robust;
  result.calibration.rejected.insert(result.calibration.rejected.begin(), measurement_rejections.begin(), measurement_rejections.end());
  result.geometry = pose_geometry(input, result.calibration);
  result.quality = check_quality(result.calibration, quality);
  result.quality_passed = std::all_of(result.quality.begin(), result.quality.end(), [](const QualityCheck& q) { return q.passed; });
  result.warnings = plain_language_warnings(result.calibration, result.geometry);

  if (accuracy.set() && result.calibration.result.parameters.valid) {
    auto a = accuracy_against_target(result.calibration.result.state.camera, result.calibration.result.parameters, accuracy);
    if (!a) return report_error("calibrate", a.error().with_context("accuracy"));
    result.accuracy = *a;
  }

  if (args->flag("advise")) {
    // The next pose's noise is the noise these images have, not the detectors' statement.
    const CalibrationInput measured = with_estimated_noise(input, result.calibration.result.noise);
    CalibrationInput used = measured;
    used.views.clear();
    for (const auto& v : measured.views)
      if (std::find(result.calibration.accepted.begin(), result.calibration.accepted.end(), v.id) != result.calibration.accepted.end())
        used.views.push_back(v);
    guidance.distortion = result.calibration.result.state.camera.intrinsics.distortion;
    auto g = advise_next_pose(used, result.calibration.result.state, guidance);
    if (!g) return report_error("calibrate", g.error().with_context("guidance"));
    result.guidance = *g;
  }

  if (Status s = write_result_files(session->directory, result); !s) return report_error("calibrate", s.error());

  // The session's scans (docs/session-format.md, "Scans"): the motion of each through the new
  // calibration, as lscal calibrate-motion SESSION computes it, in report.html; a scan that fails
  // is named, the static calibration stands.
  std::vector<ReportMotion> motions;
  std::vector<std::string> motion_lines;
  for (const ScanDirectory& scan : session->scans) {
    const std::string id = Session::scan_id(scan);
    CalibrationState state = result.calibration.result.state;
    state.camera.intrinsics.sensor_pixels = session->rig.line_sensor_pixels;
    ScanMotionOptions mo;
    mo.static_covariance = result.calibration.result.parameters;  // V's sigma covers the static calibration's error
    mo.rectified_image = session->directory / ("rectified-" + id + ".png");
    const ScanMotion sm = scan_motion(scan, state, mo);
    if (!sm.report || !sm.outputs) {
      motion_lines.push_back("warning: scan '" + id + "': no motion: " + (sm.problems.empty() ? "?" : sm.problems.front()));
      continue;
    }
    motion_lines.push_back("scan '" + id + "' (" + std::to_string(scan.lines) + " lines, " + std::to_string(scan.triggers.size()) +
                           " frames):\n" + sm.summary);
    for (const std::string& p : sm.problems) motion_lines.push_back("warning: scan '" + id + "': " + p);
    if (!sm.report->rectified_image.empty()) motion_lines.push_back("wrote " + sm.report->rectified_image + " (the rectified scan)");
    motions.push_back(*sm.report);
  }
  // One report: the static calibration, then a motion section per scan.
  if (Status s = write_file_atomically(session->directory / "report.html", render_report_html(result, report_poses, motions)); !s)
    return report_error("calibrate", s.error());

  std::optional<RigUpdate> rig_update;
  if (rig_out) {
    auto u = update_rig_file(*rig_out, rig_base, result);
    if (!u) return report_error("calibrate", u.error());
    rig_update = *u;
  }

  if (!quiet) {
    const CalibrationResult& r = result.calibration.result;
    std::printf("estimator %s, distortion %s: f = %.3f +- %.3f px, v0 = %.3f +- %.3f px; edge RMS %.4f px, marker RMS %.4f px\n",
                r.estimator.c_str(), std::string(to_string(r.state.camera.intrinsics.distortion)).c_str(), r.state.camera.intrinsics.f,
                r.parameters.stddev("f"), r.state.camera.intrinsics.v0, r.parameters.stddev("v0"), r.edges.rms, r.markers.rms);
    std::printf("%zu views used, %zu rejected\n", result.calibration.accepted.size(), result.calibration.rejected.size());
    for (const auto& rv : result.calibration.rejected) std::printf("  rejected %s (%s): %s\n", rv.view_id.c_str(), rv.stage.c_str(), rv.reason.c_str());
    for (const auto& w : result.warnings) std::printf("warning: %s\n", w.c_str());
    for (const auto& q : result.quality)
      if (!q.passed) std::printf("quality check failed: %s: %s\n", q.name.c_str(), q.detail.c_str());
    if (result.accuracy) std::printf("accuracy: %s\n", result.accuracy->summary.c_str());
    if (result.guidance) std::printf("guidance: %s\n", result.guidance->summary.c_str());
    std::printf("wrote %s/{result.yaml,result.json,report.html}\n", session->directory.string().c_str());
    for (const std::string& m : motion_lines) std::printf("%s\n", m.c_str());
    if (!motions.empty()) std::printf("report.html: a motion section for each of %zu scans\n", motions.size());
  }
  // Said even with --quiet: a script must know whether its rig file changed.
  if (rig_update) std::printf("%s\n", rig_update->message.c_str());
  return result.quality_passed ? kExitOk : kExitQualityFailed;
}

}  // namespace lscal::cli

// lscal verify: do a few new poses of a rig still agree with the calibration in its rig file?
#include <cstdio>
#include <ctime>
#include <iostream>

#include "args.h"
#include "commands.h"
#include "exit_codes.h"
#include "lscal/calib/core/file_io.h"
#include "lscal/calib/session/report.h"
#include "lscal/calib/session/verification_io.h"
#include "session_detections.h"

namespace lscal::cli {

namespace {

const char* kVerifyHelp = R"(usage: lscal verify SESSION --rig RIG [options]

Tests the poses of SESSION (1 to 3 are enough; docs/session-format.md) against the calibration
stored in the rig file RIG and its covariance (docs/method.md, "Verification"): a chi-square test
of the new poses' residuals under the stored parameters, and a Mahalanobis test of the
re-estimate of the parameters these poses determine. The verdict is pass or recalibrate; a
recalibrate names the parameter that moved and by how many sigma. Detections are cached in
SESSION/cache/ as by lscal calibrate. Writes SESSION/verification.json and
SESSION/verification.html.

options:
  --rig FILE       the rig file with the stored calibration (required)
  --alpha P        false-alarm probability of the verdict on an unchanged rig (default 0.01)
  --l1-at-high-v   the sensor's high-v end sees feature line L1 (default: low-v end)
  --redetect       ignore cached detections
  --quiet          print only the verdict line and errors

exit codes: 0 pass; 4 recalibrate (the rig no longer holds its calibration); 3 cannot test (the
rig file has no covariance, or the poses are unusable or carry no redundancy); 2 bad input
(unreadable session or rig file, bad options); 1 internal error.
)";

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

int run_verify(const Argv& argv) {
  auto args = Args::parse(argv, {"help", "quiet", "redetect", "l1-at-high-v"}, {"rig", "alpha"});
  if (!args) return report_error("verify", args.error());
  if (args->flag("help")) {
    std::cout << kVerifyHelp;
    return kExitOk;
  }
  if (args->positional().size() != 1 || !args->get("rig")) {
    std::cerr << kVerifyHelp;
    return kExitBadInput;
  }
  VerificationOptions options;
  auto alpha = args->number("alpha", options.alpha);
  if (!alpha) return report_error("verify", alpha.error());
  options.alpha = *alpha;
  if (Status s = options.check(); !s) return report_error("verify", s.error());
  const std::string rig_path = *args->get("rig");
  auto rig = load_rig_file(rig_path);
  if (!rig) return report_error("verify", rig.error());
  auto reference = reference_calibration(*rig, rig_path);
  if (!reference) return report_error("verify", reference.error());

  auto session = load_session(args->positional()[0], SessionLoadOptions{.check_images = true, .skip_bad_poses = true});
  if (!session) return report_error("verify", session.error());
  for (const auto& w : session->warnings) std::cerr << "lscal verify: warning: " << w << "\n";
  if (session->rig.rig_id != rig->rig_id || session->rig.line_sensor_pixels != rig->line_sensor_pixels)
    return report_error("verify", Error(ErrorCode::kInvalidArgument,
                                        rig_path + ": the rig file of rig '" + rig->rig_id + "' (" + std::to_string(rig->line_sensor_pixels) +
                                            "-pixel line sensor), but the session was recorded on rig '" + session->rig.rig_id + "' (" +
                                            std::to_string(session->rig.line_sensor_pixels) + " pixels)"));
  PoseMeasurementOptions measurement;
  measurement.l1_at_high_v = args->flag("l1-at-high-v");
  auto detections = session_detections(*session, measurement, args->flag("redetect"));
  if (!detections) return report_error("verify", detections.error());
  SessionInput observed = session_input(*session, *detections);
  // The stored calibration's frame camera sees the poses (the session's copy may be older).
  observed.input.frame_camera = rig->frame_camera;
  auto result = verify_calibration(observed.input, *reference, options);
  if (!result) {
    Error e = result.error();
    for (const auto& r : observed.rejected) e.message += "; pose " + r.view_id + ": " + r.reason;
    return report_error("verify", e);
  }
  for (const auto& r : observed.rejected) result->skipped.push_back({r.view_id, r.reason});

  VerificationRecord record;
  record.session = session->directory.filename().string();
  if (record.session.empty()) record.session = session->directory.parent_path().filename().string();
  record.rig_file = rig_path;
  record.rig_id = rig->rig_id;
  record.calibrated_utc = rig->calibration->calibrated_utc;
  record.created_utc = utc_now();
  record.software_version = software_version();
  record.result = *result;
  if (Status s = write_file_atomically(session->directory / "verification.json", verification_to_json(record).dump(2) + "\n"); !s)
    return report_error("verify", s.error());
  if (Status s = write_file_atomically(session->directory / "verification.html", render_verification_html(record)); !s)
    return report_error("verify", s.error());

  if (!args->flag("quiet")) {
    std::printf("%s: %zu poses tested against %s (%d detections from the cache, %d measured)\n", session->directory.string().c_str(),
                result->views.size(), rig_path.c_str(), detections->cached, detections->measured);
    for (const auto& s : result->skipped) std::printf("  not used: %s: %s\n", s.id.c_str(), s.reason.c_str());
    std::printf("wrote %s/{verification.json,verification.html}\n", session->directory.string().c_str());
  }
  std::printf("%s: %s\n", to_string(result->verdict), result->summary.c_str());
  switch (result->verdict) {
    case Verdict::kPass: return kExitOk;
    case Verdict::kRecalibrate: return kExitRecalibrate;
    case Verdict::kCannotTest: return kExitQualityFailed;
  }
  return kExitInternal;
}

}  // namespace lscal::cli

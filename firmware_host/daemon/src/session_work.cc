#include "lscal/daemon/session_work.h"

#include <sys/statvfs.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <limits>
#include <map>
#include <sstream>

#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/replay.h"
#include "lscal/acquire/scan_replay.h"
#include "lscal/calib/core/file_io.h"
#include "lscal/calib/core/fixed_decimals.h"
#include "lscal/calib/estimate/calibrate.h"
#include "lscal/calib/estimate/view_rejection.h"
#include "lscal/calib/measure/image_io.h"
#include "lscal/calib/session/pose_measurement.h"
#include "lscal/calib/session/report.h"
#include "lscal/daemon/pose_view.h"
#include "lscal/daemon/protocol.h"

namespace lscal::daemon {

Status prepare_rig_file_and_session_root(const DaemonConfig& config, const SimulatedRig* truth) {
  std::error_code ec;
  if (truth && !std::filesystem::exists(config.rig_file)) {
    std::filesystem::create_directories(config.rig_file.parent_path(), ec);
    Status w = write_file_atomically(config.rig_file, rig_to_yaml(simulated_rig_file(*truth, config.rig_id)));
    if (!w) return w.error().with_context(config.source + ": rig_file");
  }
  auto rig = load_rig_file(config.rig_file.string());
  if (!rig) return rig.error().with_context(config.source + ": rig_file");
  std::filesystem::create_directories(config.session_root, ec);
  if (ec || !std::filesystem::is_directory(config.session_root))
    return Error(ErrorCode::kIo, config.source + ": session_root " + config.session_root.string() +
                                     ": cannot create the directory (" + ec.message() + ")");
  return Status::ok();
}

Expected<std::filesystem::path> session_path(const DaemonConfig& config, const std::string& name, bool must_exist) {
  if (Status s = check_session_name(name); !s) return s.error();
  const std::filesystem::path dir = config.session_root / name;
  std::error_code ec;
  const auto st = std::filesystem::symlink_status(dir, ec);
  if (st.type() == std::filesystem::file_type::symlink)
    return Error(ErrorCode::kInvalidArgument, "session '" + name + "' in " + config.session_root.string() +
                                                  " is a symbolic link: refused (a session is a directory inside the session root)");
  if (must_exist && st.type() != std::filesystem::file_type::directory)
    return Error(ErrorCode::kNotFound, "no session '" + name + "' in " + config.session_root.string());
  return dir;
}

Status check_free_space(const DaemonConfig& config) {
  struct statvfs vfs{};
  if (::statvfs(config.session_root.c_str(), &vfs) != 0)
    return Error(ErrorCode::kIo, "session_root " + config.session_root.string() + ": " + std::strerror(errno));
  const uint64_t free_bytes = static_cast<uint64_t>(vfs.f_bavail) * vfs.f_frsize;
  if (free_bytes < config.min_free_bytes)
    return Error(ErrorCode::kNoSpace, "session_root " + config.session_root.string() + " is full: " +
                                          std::to_string(free_bytes >> 20) + " MiB free, min_free_mb is " +
                                          std::to_string(config.min_free_bytes >> 20) + " (free space or move session_root)");
  return Status::ok();
}

Expected<std::shared_ptr<SessionWriter>> create_session(const std::filesystem::path& dir, const DaemonConfig& config,
                                                        const RigDevices& devices, const Pattern& pattern) {
  auto rig = load_rig_file(config.rig_file.string());
  if (!rig) return rig.error();
  SessionManifest m;
  m.rig_id = rig->rig_id;
  const auto& lc = devices.line_config();
  const auto& fc = devices.frame_config();
  m.capture.line_width_px = lc.width;
  m.capture.lines_per_capture = lc.lines_per_capture;
  m.capture.line_rate_hz = lc.line_rate_hz.value_or(0.0);
  m.capture.line_exposure_us = lc.exposure_us.value_or(0.0);
  m.capture.frame_width_px = fc.width;
  m.capture.frame_height_px = fc.height;
  m.capture.bit_depth = lc.pixel_format == acquire::LinePixelFormat::kMono8 ? 8 : 16;
  // Mono12 (and Mono12Packed, unpacked) arrive as 12-bit values in 16-bit images: the session says
  // so (format version 2), or every reader would take them for dark 16-bit data.
  const bool mono12 = lc.pixel_format == acquire::LinePixelFormat::kMono12 || lc.pixel_format == acquire::LinePixelFormat::kMono12Packed;
  m.capture.line_significant_bits = mono12 ? 12 : 0;
  m.capture.trigger = std::string(acquire::to_string(lc.trigger)) + " via " + config.devices.trigger.backend;
  auto writer = SessionWriter::create(dir, m, *rig, pattern);
  if (!writer) return writer.error();
  return std::make_shared<SessionWriter>(std::move(*writer));
}

Expected<std::shared_ptr<SessionWriter>> resume_session(const std::filesystem::path& dir) {
  auto writer = SessionWriter::resume(dir);
  if (!writer) return writer.error().with_context("resuming session '" + dir.filename().string() + "'");
  return std::make_shared<SessionWriter>(std::move(*writer));
}

nlohmann::json PoseQuality::to_json() const {
  return {{"pose", pose_id},          {"accepted", accepted},
          {"pattern_found", pattern_found}, {"markers", markers},
          {"markers_expected", markers_expected}, {"edges", edges},
          {"edges_expected", edges_expected}, {"sync_skew_us", sync_skew_us},
          {"problems", problems}};
}

int64_t exposure_on_host_clock(int64_t device_ns, int64_t host_ns, int64_t trigger_ns, bool exposes_on_trigger) {
  constexpr int64_t kSameClockWindowNs = 10'000'000'000;
  if (device_ns > 0 && device_ns <= host_ns && host_ns - device_ns <= kSameClockWindowNs) return device_ns;
  if (exposes_on_trigger && trigger_ns > 0) return trigger_ns;
  return host_ns;
}

double sync_skew_us(int64_t line_exposure_ns, int64_t frame_exposure_ns) {
  return static_cast<double>(frame_exposure_ns - line_exposure_ns) * 1e-3;
}

namespace {

std::string utc_now() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

PoseMeasurementOptions measurement_options(const DaemonConfig& config) {
  PoseMeasurementOptions o;
  o.l1_at_high_v = config.l1_at_high_v;
  o.require_all_markers = config.pose_quality.require_all_markers;
  return o;
}

// Measured detections of a pose: from the session's cache, or measured now and cached.
CachedDetections detections_of(const Session& session, const PoseRecord& pose, const DaemonConfig& config) {
  const PoseMeasurementOptions options = measurement_options(config);
  if (auto cached = load_cached_detections(session, pose, detector_key(options))) return *cached;
  auto measured = measure_pose(session, pose, options);
  if (!measured) {
    // Unreadable images: the pose is judged rejected with the reason; nothing to cache.
    CachedDetections failed;
    failed.pose_id = pose.id;
    failed.failure = measured.error().message;
    return failed;
  }
  CachedDetections d = std::move(*measured);
  // A cache that cannot be written costs only a re-measurement later.
  (void)store_cached_detections(session, d);
  return d;
}

PoseQuality judge(const Session& session, const PoseRecord& pose, const CachedDetections& d, const DaemonConfig& config) {
  PoseQuality q;
  q.pose_id = pose.id;
  q.markers_expected = static_cast<int>(session.pattern.markers.size());
  q.edges_expected = 2 * session.pattern.num_triangles;
  q.markers = static_cast<int>(d.markers.size());
  q.edges = static_cast<int>(d.edges.size());
  q.sync_skew_us = pose.sync_skew_us;
  q.pattern_found = q.markers > 0 && (!config.pose_quality.require_all_markers || q.markers == q.markers_expected);
  if (!d.failure.empty()) q.problems.push_back(d.failure);
  if (!q.pattern_found && d.failure.empty())
    q.problems.push_back("pattern not found in the frame image (" + std::to_string(q.markers) + " of " +
                         std::to_string(q.markers_expected) + " markers)");
  if (q.edges != q.edges_expected && d.failure.empty())
    q.problems.push_back("line capture shows " + std::to_string(q.edges) + " of " + std::to_string(q.edges_expected) +
                         " pattern edges: the scan line must cross every triangle");
  if (std::abs(q.sync_skew_us) > config.pose_quality.max_sync_skew_us) {
    std::ostringstream m;
    m << "sync skew " << q.sync_skew_us << " us exceeds pose_quality.max_sync_skew_us = "
      << config.pose_quality.max_sync_skew_us << " us";
    q.problems.push_back(m.str());
  }
  q.accepted = q.problems.empty();
  return q;
}

CalibrationInput input_frame(const Session& session) {
  CalibrationInput input;
  input.pattern = session.pattern;
  input.frame_camera = session.rig.frame_camera;
  input.line_sensor_pixels = session.rig.line_sensor_pixels;
  return input;
}

struct CollectedViews {
  CalibrationInput input;
  std::vector<PoseQuality> qualities;
  std::vector<ReportPose> report_poses;
  int poses = 0;
};

CollectedViews collect_views(const Session& session, const DaemonConfig& config) {
  CollectedViews c;
  c.input = input_frame(session);
  const std::set<std::string> discarded = load_discarded(session.directory);
  for (const PoseRecord& pose : session.poses) {
    if (discarded.count(pose.id)) continue;
    ++c.poses;
    CachedDetections d = detections_of(session, pose, config);
    PoseQuality q = judge(session, pose, d, config);
    c.report_poses.push_back({pose.id, d.line_profile, d.edges, q.accepted ? "" : q.problems.front()});
    if (q.accepted) c.input.views.push_back({pose.id, d.markers, d.edges});
    c.qualities.push_back(std::move(q));
  }
  return c;
}

double stddev_or_nan(const CalibrationResult& r, const char* name) { return r.parameters.stddev(name); }

// Each image is decoded once, by the measurement.
Expected<Session> load_session_for_measurement(const std::filesystem::path& session_dir) {
  SessionLoadOptions options;
  options.check_images = false;
  return load_session(session_dir, options);
}

// A rig of acquire's replay cameras (line and frame camera settings as given), triggered through an
// in-memory line.
acquire::RigConfig replay_rig_of(std::map<std::string, std::string> line, std::map<std::string, std::string> frame) {
  const auto spec = [](const char* role, const char* backend, std::map<std::string, std::string> values) {
    return acquire::BackendSpec{role, backend, acquire::Settings(std::string(role) + " (" + backend + ")", std::move(values))};
  };
  acquire::RigConfig rc;
  rc.line_camera = spec("line_camera", "replay", std::move(line));
  rc.frame_camera = spec("frame_camera", "replay", std::move(frame));
  rc.trigger = spec("trigger", "in_memory", {});
  rc.button = spec("button", "in_memory", {});
  rc.status_led = spec("status_led", "in_memory", {{"line", "replay_led"}});
  return rc;
}

// The rig that replays `session`: acquire's replay cameras, triggered through an in-memory line,
// each delivering the recorded captures in the recorded order with the recorded timing.
acquire::RigConfig replay_rig(const Session& session) {
  const auto& cap = session.manifest.capture;
  return replay_rig_of({{"width", std::to_string(session.rig.line_sensor_pixels)},
                        {"lines_per_capture", std::to_string(std::max(1, cap.lines_per_capture))},
                        {"pixel_format", cap.bit_depth == 8 ? "Mono8" : "Mono16"},
                        {"trigger", "Line0"}},
                       {{"width", std::to_string(session.rig.frame_camera.width)},
                        {"height", std::to_string(session.rig.frame_camera.height)},
                        {"pixel_format", cap.bit_depth == 8 ? "GREY" : "Y16"},
                        {"external_trigger", "true"}});
}

// The rig that replays one recorded scan: acquire's replay cameras streaming it (scan_replay.h),
// the line camera as wide as the scan with its buffers, the frame camera of its frames' size, an
// in-memory trigger between them.
acquire::RigConfig replay_scan_rig(const acquire::ScanReplaySource& source, const RigFile& rig) {
  const ScanDirectory& scan = source.scan();
  const cv::Size frame = source.frame_size().area() > 0 ? source.frame_size() : cv::Size(rig.frame_camera.width, rig.frame_camera.height);
  std::map<std::string, std::string> line = {{"width", std::to_string(scan.sensor_pixels)},
                                             {"lines_per_capture", std::to_string(source.lines_per_buffer())},
                                             {"pixel_format", scan.significant_bits == 8 ? "Mono8" : "Mono16"},
                                             {"trigger", "Line0"}};
  if (scan.clock.kind == LineClock::Kind::kEncoder) {
    // An encoder scan replays on a LineStart camera with the recorded clock (scan_replay.h).
    std::ostringstream um;
    um.precision(17);
    um << scan.clock.metres_per_tick * 1e6;
    line["trigger_selector"] = "LineStart";
    line["encoder_divider"] = std::to_string(scan.clock.encoder_divider);
    line["encoder_um_per_tick"] = um.str();
  }
  return replay_rig_of(std::move(line),
                       {{"width", std::to_string(frame.width)},
                        {"height", std::to_string(frame.height)},
                        {"pixel_format", source.frame_depth() == CV_16U ? "Y16" : "GREY"},
                        {"external_trigger", "true"}});
}

}  // namespace

PoseQuality measure_stored_pose(const Session& session, const PoseRecord& pose, const DaemonConfig& config) {
  return judge(session, pose, detections_of(session, pose, config), config);
}

std::set<std::string> load_discarded(const std::filesystem::path& session_dir) {
  std::set<std::string> ids;
  auto text = read_file(session_dir / kDiscardedFile);
  if (!text) return ids;
  nlohmann::json j = nlohmann::json::parse(*text, nullptr, false);
  if (j.is_object() && j.contains("discarded") && j["discarded"].is_array())
    for (const auto& id : j["discarded"])
      if (id.is_string()) ids.insert(id.get<std::string>());
  return ids;
}

Status store_discarded(const std::filesystem::path& session_dir, const std::set<std::string>& ids) {
  nlohmann::json j = {{"format", "lscal-discarded"}, {"format_version", 1}, {"discarded", ids}};
  return write_file_atomically(session_dir / kDiscardedFile, j.dump(2) + "\n");
}

nlohmann::json SessionProgress::to_json() const {
  nlohmann::json j = {{"poses", poses}, {"accepted", accepted}, {"enough", enough}, {"advice", advice}};
  if (guidance) {
    j["sigma_f_px"] = std::isfinite(guidance->sigma_f_px) ? nlohmann::json(guidance->sigma_f_px) : nlohmann::json(nullptr);
    j["sigma_v0_px"] = std::isfinite(guidance->sigma_v0_px) ? nlohmann::json(guidance->sigma_v0_px) : nlohmann::json(nullptr);
    j["f_px"] = guidance->f_px;
    if (guidance->position_error) {
      // How close each part of the sensor is to the user's target (worst first is in the summary).
      const PositionErrorProfile& pe = *guidance->position_error;
      nlohmann::json points = nlohmann::json::array();
      for (const auto& pt : pe.points) points.push_back({{"v_px", pt.v_px}, {"radius_mm", pt.radius_mm}});
      j["position_error"] = {{"working_distance_m", pe.working_distance_m}, {"worst_mm", pe.worst_mm}, {"worst_v_px", pe.worst_v_px},
                             {"points", points}};
    }
    if (guidance->next)
      j["next"] = {{"distance_m", guidance->next->distance_m},
                   {"tilt_deg", guidance->next->tilt_deg},
                   {"turn_deg", guidance->next->turn_deg},
                   {"cut_position", guidance->next->cut_position},
                   {"sensor_position", guidance->next->sensor_position},
                   {"predicted_sigma_f_px", guidance->next->predicted_sigma_f_px},
                   {"predicted_sigma_v0_px", guidance->next->predicted_sigma_v0_px},
                   {"instruction", guidance->next->instruction}};
  }
  return j;
}

Expected<SessionProgress> evaluate_progress(const Session& session, const DaemonConfig& config) {
  CollectedViews c = collect_views(session, config);
  SessionProgress p;
  p.poses = c.poses;
  p.accepted = static_cast<int>(c.input.views.size());
  constexpr int kMinViewsForEstimate = 3;
  if (p.accepted < kMinViewsForEstimate) {
    p.advice = std::to_string(p.accepted) + " good pose(s) so far; show the pattern at " +
               std::to_string(kMinViewsForEstimate - p.accepted) +
               " more different tilt(s) before the first estimate";
    return p;
  }
  CalibrationOptions options;
  options.select_distortion = false;
  auto estimate = calibrate(c.input, options);
  if (!estimate) {
    p.advice = "no estimate from the good poses yet (" + estimate.error().message + "); add a pose at another tilt";
    return p;
  }
  GuidanceOptions g = config.guidance;
  // The user's accuracy (mm on the view plane; config guidance.position_mm, overridden by the
  // session's rig file) replaces the sigma targets.
  if (session.rig.accuracy && session.rig.accuracy->set()) g.accuracy = *session.rig.accuracy;
  auto guidance = advise_next_pose(c.input, estimate->state, g);
  if (!guidance) {
    p.advice = "guidance unavailable: " + guidance.error().message;
    return p;
  }
  p.enough = guidance->enough;
  p.advice = guidance->next ? guidance->next->instruction : guidance->summary;
  p.guidance = std::move(*guidance);
  return p;
}

Expected<SessionProgress> session_progress(const std::filesystem::path& session_dir, const DaemonConfig& config) {
  auto session = load_session_for_measurement(session_dir);
  if (!session) return session.error();
  return evaluate_progress(*session, config);
}

Status store_pose(SessionWriter& writer, const RigDevices& devices, const std::string& pose_id,
                  const acquire::StereoPair& pair) {
  PoseRecord record;
  record.id = pose_id;
  record.trigger_sequence = pair.trigger_sequence;
  record.trigger_ns = pair.trigger_ns;
  record.line_buffer_ns = pair.line.host_timestamp_ns;
  record.frame_buffer_ns = pair.frame.host_timestamp_ns;
  const bool line_on_trigger = devices.line_config().trigger != acquire::TriggerSource::kFreeRunning;
  const bool frame_on_trigger = devices.frame_config().external_trigger;
  record.sync_skew_us = sync_skew_us(
      exposure_on_host_clock(pair.line.device_timestamp_ns, pair.line.host_timestamp_ns, pair.trigger_ns, line_on_trigger),
      exposure_on_host_clock(pair.frame.device_timestamp_ns, pair.frame.host_timestamp_ns, pair.trigger_ns, frame_on_trigger));
  record.line_exposure_us = devices.line_config().exposure_us.value_or(0.0);
  record.line_camera_id = devices.line_camera_name();
  record.frame_camera_id = devices.frame_camera_name();
  return writer.add_pose(record, pair.frame.image, pair.line.image);
}

Expected<MeasuredPose> measure_new_pose(const std::filesystem::path& session_dir, const std::string& pose_id,
                                        const DaemonConfig& config, const cv::Mat& frame_image) {
  auto session = load_session_for_measurement(session_dir);
  if (!session) return session.error();
  const PoseRecord* pose = session->find_pose(pose_id);
  if (!pose) return Error(ErrorCode::kInternal, session_dir.string() + ": pose " + pose_id + " is not in the journal it was stored in");
  MeasuredPose m;
  const CachedDetections detections = detections_of(*session, *pose, config);
  m.quality = judge(*session, *pose, detections, config);
  m.view = pose_view(session->pattern, session->rig.frame_camera, detections, m.quality.to_json(), frame_image);
  if (auto progress = evaluate_progress(*session, config)) m.progress = std::move(*progress);
  return m;
}

Expected<std::string> discard_last_pose(const SessionWriter& writer) {
  auto discarded = load_discarded(writer.directory());
  const auto& ids = writer.pose_ids();
  auto last = std::find_if(ids.rbegin(), ids.rend(), [&](const std::string& id) { return !discarded.count(id); });
  if (last == ids.rend())
    return Error(ErrorCode::kNotFound, "no pose to discard in session '" + writer.directory().filename().string() + "'");
  discarded.insert(*last);
  if (Status s = store_discarded(writer.directory(), discarded); !s) return s.error();
  return *last;
}

nlohmann::json CalibrationOutcome::to_json() const {
  const CalibrationResult& r = result.calibration.result;
  const auto& in = r.state.camera.intrinsics;
  nlohmann::json checks = nlohmann::json::array();
  for (const auto& q : result.quality) checks.push_back({{"name", q.name}, {"passed", q.passed}, {"detail", q.detail}});
  nlohmann::json rejected = nlohmann::json::array();
  for (const auto& v : result.calibration.rejected) rejected.push_back({{"view", v.view_id}, {"reason", v.reason}});
  nlohmann::json motions_json = nlohmann::json::array();
  for (const ScanMotion& m : motions) motions_json.push_back(scan_motion_json(m));
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"session", result.session},
          {"f_px", in.f},
          {"sigma_f_px", num(stddev_or_nan(r, "f"))},
          {"v0_px", in.v0},
          {"sigma_v0_px", num(stddev_or_nan(r, "v0"))},
          {"distortion_model", to_string(in.distortion)},
          {"k", in.k},
          {"variance_factor", r.variance_factor},
          {"accepted_views", result.calibration.accepted},
          {"rejected_views", rejected},
          {"quality_passed", result.quality_passed},
          {"quality", checks},
          {"warnings", result.warnings},
          {"result_json", result_json.string()},
          {"report_html", report_html.string()},
          {"rig_updated", rig_updated},
          {"rig_message", rig_message},
          {"motions", motions_json}};
}

Expected<CalibrationOutcome> calibrate_session(const std::filesystem::path& session_dir, const DaemonConfig& config,
                                               bool update_rig) {
  auto session = load_session_for_measurement(session_dir);
  if (!session) return session.error();
  CollectedViews c = collect_views(*session, config);
  if (static_cast<int>(c.input.views.size()) < config.quality.min_accepted_views)
    return Error(ErrorCode::kDegenerate, session_dir.filename().string() + ": " + std::to_string(c.input.views.size()) +
                                             " good pose(s); calibration needs at least " +
                                             std::to_string(config.quality.min_accepted_views));
  CalibrationOptions options;  // MLE with distortion-model selection
  auto robust = calibrate_rejecting_bad_views(c.input, options);
  if (!robust) return robust.error().with_context(session_dir.filename().string());

  CalibrationOutcome out;
  SessionResult& s = out.result;
  s.session = session_dir.filename().string();
  s.rig_id = session->manifest.rig_id;
  s.software_version = software_version();
  s.created_utc = utc_now();
  s.num_poses = static_cast<int>(session->poses.size());
  s.calibration = std::move(*robust);
  s.geometry = pose_geometry(c.input, s.calibration);
  s.quality = check_quality(s.calibration, config.quality);
  s.quality_passed = !s.quality.empty();
  for (const auto& q : s.quality) s.quality_passed = s.quality_passed && q.passed;
  s.warnings = plain_language_warnings(s.calibration, s.geometry);
  for (const auto& q : c.qualities)
    if (!q.accepted) s.warnings.push_back("pose " + q.pose_id + " left out: " + q.problems.front());

  if (Status w = write_result_files(session_dir, s); !w) return w.error();
  out.result_json = session_dir / "result.json";
  out.report_html = session_dir / "report.html";
  // The session's scans: the motion of each through the new calibration (as lscal calibrate).
  std::vector<ReportMotion> motions;
  for (const ScanDirectory& scan : session->scans) {
    CalibrationState state = s.calibration.result.state;
    state.camera.intrinsics.sensor_pixels = session->rig.line_sensor_pixels;
    ScanMotionOptions mo;
    mo.static_covariance = s.calibration.result.parameters;
    mo.rectified_image = session_dir / ("rectified-" + Session::scan_id(scan) + ".png");
    out.motions.push_back(scan_motion(scan, state, mo));
    if (out.motions.back().report) motions.push_back(*out.motions.back().report);
  }
  // One report: the static calibration, then a motion section per scan.
  if (Status w = write_file_atomically(out.report_html, render_report_html(s, c.report_poses, motions)); !w) return w.error();

  if (!update_rig) {
    out.rig_message = "rig file not updated (replay)";
  } else {
    // Only a result that passed its quality checks reaches the rig file (shared with `lscal calibrate --update-rig`).
    auto u = update_rig_file(config.rig_file, session->rig, s);
    if (!u) return u.error();
    out.rig_updated = u->updated;
    out.rig_message = u->message;
  }
  return out;
}

std::string next_scan_id(const std::filesystem::path& session_dir) {
  int highest = 0;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(session_dir / "scans", ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() == 4 && name[0] == 's' && std::all_of(name.begin() + 1, name.end(), [](char ch) { return ch >= '0' && ch <= '9'; }))
      highest = std::max(highest, std::stoi(name.substr(1)));
  }
  char id[16];
  std::snprintf(id, sizeof id, "s%03d", highest + 1);
  return id;
}

Expected<ScanDirectory> scan_description(const RigDevices& devices, const ScanConfig& scan, const ChessboardTarget& board) {
  const acquire::LineScanConfig lc = devices.scan_line_camera(scan);
  auto clock = lc.scan_line_clock();
  if (!clock) return clock.error().with_context(devices.line_camera_name() + " during a scan");
  ScanDirectory d;
  d.sensor_pixels = lc.width;
  d.significant_bits = lc.pixel_format == acquire::LinePixelFormat::kMono8                                                  ? 8
                       : lc.pixel_format == acquire::LinePixelFormat::kMono12 || lc.pixel_format == acquire::LinePixelFormat::kMono12Packed ? 12
                                                                                                                            : 16;
  d.clock = *clock;
  d.target = ScanTargetKind::kChessboard;
  d.board = board;
  return d;
}

std::variant<RecordedScan, ScanFailure> record_session_scan(SessionWriter& writer, RigDevices& devices,
                                                           acquire::ConveyorRenderer* conveyor, const std::string& scan_id,
                                                           int lines, const ScanConfig& config) {
  const ChessboardTarget board = conveyor ? conveyor->scene().board : config.board;
  auto description = scan_description(devices, config, board);
  if (!description) return ScanFailure{description.error().with_context("scan " + scan_id)};
  // The simulated conveyor renders its scene at the first scan (seconds), then serves it.
  if (conveyor)
    if (Status s = conveyor->begin_scan(); !s) return ScanFailure{s.error().with_context("the simulated conveyor")};
  auto scan = writer.begin_scan(scan_id, *description);
  if (!scan) {
    if (conveyor) conveyor->end_scan();
    return ScanFailure{scan.error().with_context("scan " + scan_id)};
  }
  acquire::ScanRecordOptions o;
  o.lines = lines;
  o.trigger_every = config.trigger_every;
  o.first_trigger = config.first_trigger;
  o.chunk_lines = config.chunk_lines;
  o.ring_chunks = static_cast<size_t>(config.ring_chunks);
  o.chunk_compression = config.chunk_compression;
  o.max_frame_skew = std::chrono::microseconds(static_cast<int64_t>(std::llround(config.max_frame_skew_ms * 1e3)));
  o.line_latency = std::chrono::microseconds(static_cast<int64_t>(std::llround(config.line_latency_ms * 1e3)));
  bool restored = true;
  auto recorded = devices.record_scan(*scan, o, config, restored);
  if (conveyor) conveyor->end_scan();
  if (!recorded) return ScanFailure{recorded.error(), !restored || recorded.error().code == ErrorCode::kUnavailable};
  if (!restored) return ScanFailure{Error(ErrorCode::kUnavailable, "the cameras did not come back from the scan"), true};
  return RecordedScan{scan->directory(), std::move(*recorded)};
}

std::optional<nlohmann::json> conveyor_truth_json(const ScanScene& scene, const SimulationConfig& simulation) {
  MotionCalibration truth;
  truth.geometry = scene.geometry;
  MotionOutputsOptions oo;
  oo.clock = scene.clock;
  const bool encoder = scene.clock.kind == LineClock::Kind::kEncoder;
  // An encoder scan's belt runs at the conveyor's mean speed (its lines are the encoder's, whatever the speed).
  oo.speed_m_per_s = encoder ? simulation.conveyor_speed_mm_per_s * 1e-3 : scene.geometry.velocity.norm() * scene.clock.line_rate_hz;
  auto out = motion_outputs(truth, oo);
  if (!out) return std::nullopt;
  const Eigen::Vector3d v = scene.geometry.velocity * 1e3;
  nlohmann::json j{{"velocity_mm_per_line", {v.x(), v.y(), v.z()}},
                   {"speed_m_per_s", oo.speed_m_per_s},
                   {"along_track_mm_per_line", out->along_track_mm_per_line.value},
                   {"across_track_mm_per_px", out->across_track_mm_per_px.value}};
  if (encoder) {
    j["along_track_mm_per_tick"] = out->along_track_mm_per_tick.value;
    j["encoder_divider"] = scene.clock.encoder_divider;
    j["um_per_tick"] = scene.clock.metres_per_tick * 1e6;
    j["square_pixel_encoder_divider"] = out->square_pixel_encoder_divider.value;
    j["speed_variation"] = simulation.conveyor_speed_variation;
  } else {
    j["square_pixel_line_rate_hz"] = out->square_pixel_line_rate_hz.value;
    j["line_rate_hz"] = scene.clock.line_rate_hz;
  }
  return j;
}

ScanMotion check_scan(const std::filesystem::path& session_dir, const std::string& scan_id, const DaemonConfig& config) {
  ScanMotion none;
  none.scan_id = scan_id;
  auto scan = load_scan_directory((session_dir / "scans" / scan_id).string());
  if (!scan) {
    none.problems.push_back("the recorded scan does not load: " + scan.error().message);
    return none;
  }
  none.lines = scan->lines;
  none.lost_lines = scan->lost_lines();
  none.triggers = static_cast<int>(scan->triggers.size());
  auto rig = load_rig_file(config.rig_file.string());
  auto state = rig ? static_calibration(*rig) : Expected<CalibrationState>(rig.error());
  if (!state) {
    none.problems.push_back("no line-scan calibration in the rig file yet (" + state.error().message + ")");
    none.advice = "calibrate the static poses first (capture until the guidance says enough, then calibrate); lscalctl calibrate "
                  "then computes this scan's motion";
    return none;
  }
  ScanMotionOptions mo;
  if (rig->calibration->covariance.valid) mo.static_covariance = rig->calibration->covariance;
  mo.rectified_image = session_dir / ("rectified-" + scan_id + ".png");
  return scan_motion(*scan, *state, mo);
}

nlohmann::json scan_motion_json(const ScanMotion& m) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  auto quantity = [&](const Quantity& q) { return nlohmann::json{{"value", num(q.value)}, {"sigma", num(q.sigma)}, {"unit", q.unit}}; };
  nlohmann::json j = {{"scan", m.scan_id},          {"usable", m.usable},   {"problems", m.problems},
                      {"advice", m.advice},          {"lines", m.lines},     {"lost_lines", m.lost_lines},
                      {"triggers", m.triggers},      {"frames_used", m.frames_used}, {"notes", m.notes}};
  if (m.report && m.outputs) {
    const MotionOutputs& o = *m.outputs;
    j["estimator"] = m.report->joint.estimator;
    j["velocity_mm_per_line"] = {quantity(o.velocity_mm_per_line[0]), quantity(o.velocity_mm_per_line[1]), quantity(o.velocity_mm_per_line[2])};
    j["speed_mm_per_line"] = quantity(o.speed_mm_per_line);
    j["along_track_mm_per_line"] = quantity(o.along_track_mm_per_line);
    j["across_track_mm_per_px"] = quantity(o.across_track_mm_per_px);
    j["shear_deg"] = quantity(o.shear_deg);
    const LineClock& clock = m.report->outputs.clock;
    if (clock.kind == LineClock::Kind::kEncoder) {
      // Lines are the encoder's: the travel per pulse, and the divider that gives square pixels.
      j["line_clock"] = {{"kind", "encoder"}, {"um_per_tick", clock.metres_per_tick * 1e6}, {"encoder_divider", clock.encoder_divider}};
      j["along_track_mm_per_tick"] = quantity(o.along_track_mm_per_tick);
      j["square_pixel_encoder_divider"] = quantity(o.square_pixel_encoder_divider);
      j["encoder_divider_for_square_pixels"] = o.encoder_divider;
      j["encoder_aspect"] = num(o.encoder_aspect);
    } else {
      j["line_clock"] = {{"kind", "time"}, {"line_rate_hz", clock.line_rate_hz}};
      j["square_pixel_line_rate_hz"] = quantity(o.square_pixel_line_rate_hz);
      j["speed_m_per_s"] = num(m.report->outputs.speed_m_per_s);
    }
    j["rotation_deg"] = m.report->joint.scan_rotation_deg;
    j["frame_rms_px"] = m.frame_rms_px;
    j["static_uncertainty_included"] = m.static_uncertainty_included;
    j["rectified_image"] = m.report->rectified_image.empty() ? nlohmann::json(nullptr) : nlohmann::json(m.report->rectified_image);
    j["summary"] = m.summary;
  }
  return j;
}

nlohmann::json transport_json(const acquire::TransportStats& t) {
  return {{"completed_buffers", t.completed_buffers}, {"failures", t.failures},
          {"underruns", t.underruns},                 {"missing_frames", t.missing_frames},
          {"missing_packets", t.missing_packets},     {"resend_requests", t.resend_requests},
          {"resent_packets", t.resent_packets},       {"received_packets", t.received_packets},
          {"socket_drops", t.socket_drops},           {"receive_path", t.receive_path},
          {"stream_thread", t.stream_thread},         {"receive_thread", t.receive_thread},
          {"socket_buffer_requested", t.socket_buffer_requested}, {"socket_buffer_limit", t.socket_buffer_limit}};
}

namespace {

// What the operator can do about lines lost to `cause` (record_scan's causes, scan_recorder.h).
std::string loss_remedy(const std::string& cause) {
  auto starts = [&](const char* p) { return cause.rfind(p, 0) == 0; };
  if (starts("buffer underrun"))
    return "the receive side fell behind (no free buffer): give the stream thread realtime priority (CAP_SYS_NICE), more "
           "buffers or fewer lines per buffer, or a less loaded host";
  if (starts("missing packets"))
    return "packets never arrived: enable packet_resend, raise the socket buffer (net.core.rmem_max), check the link and "
           "jumbo frames";
  if (starts("frame-id gap")) return "buffers the camera sent never reached the host: check the link and the NIC's ring";
  if (starts("queue full")) return "the recorder fell behind the camera: fewer lines per buffer or a less loaded host";
  if (starts("ring full"))
    return "the disk fell behind the stream: scan.chunk_compression 0 (stored chunks), more scan.ring_chunks or a faster disk";
  return "see the journal";
}

}  // namespace

std::vector<std::string> scan_loss_advice(const acquire::ScanRecordResult& r) {
  std::vector<std::pair<std::string, int>> by_cause;  // in order of first appearance
  std::map<std::string, std::string> ranges;
  for (const ScanLoss& l : r.losses) {
    auto it = std::find_if(by_cause.begin(), by_cause.end(), [&](const auto& c) { return c.first == l.cause; });
    if (it == by_cause.end()) it = by_cause.insert(by_cause.end(), {l.cause, 0});
    it->second += l.lines;
    std::string& text = ranges[l.cause];
    if (std::count(text.begin(), text.end(), ',') < 3) {
      text += (text.empty() ? "" : ", ") + std::to_string(l.first_line) + ".." + std::to_string(l.first_line + l.lines - 1);
    } else if (text.size() < 4 || text.compare(text.size() - 4, 4, ", ...") != 0) {
      text += ", ...";
    }
  }
  std::vector<std::string> out;
  for (const auto& [cause, lines] : by_cause)
    out.push_back(std::to_string(lines) + " line(s) lost to " + cause + " (lines " + ranges[cause] + "): " + loss_remedy(cause));
  return out;
}

std::string scan_summary_text(const std::string& scan_id, const acquire::ScanRecordResult& r) {
  std::ostringstream o;
  o << "scan " << scan_id << ": " << r.status << ", " << r.recorded_lines << " of " << r.lines << " lines recorded";
  if (r.lost_lines() > 0) {
    std::map<std::string, int> by_cause;
    for (const ScanLoss& l : r.losses) by_cause[l.cause] += l.lines;
    o << " (" << r.lost_lines() << " lost:";
    bool first = true;
    for (const auto& [cause, lines] : by_cause) o << (first ? " " : "; ") << lines << " " << cause, first = false;
    o << ")";
  }
  o << ", " << r.frames << " frame(s)";
  if (r.frames_missing > 0) o << " (" << r.frames_missing << " missing)";
  if (r.frames_by_timestamp)
    o << " paired by timestamp (largest skew " << fixed_decimals(r.max_frame_skew_ms, 2) << " ms; at their exposure lines, up to "
      << fixed_decimals(r.max_exposure_offset_lines, 1) << " lines from their pulses')";
  else o << " triggered";
  const acquire::TransportStats& t = r.transport;
  o << "; transport: " << t.completed_buffers << " buffers, " << t.failures << " failed, " << t.underruns << " underruns, "
    << t.missing_frames << " missing frames, " << t.missing_packets << " missing packets, " << t.resend_requests << " resend requests ("
    << t.resent_packets << " resent), " << t.socket_drops << " socket drops";
  if (!t.receive_path.empty()) o << ", " << t.receive_path;
  if (!t.stream_thread.empty()) o << ", stream thread " << t.stream_thread;
  if (!t.receive_thread.empty()) o << ", receive thread " << t.receive_thread;
  o << "; " << fixed_decimals(r.seconds, 2) << " s, ring peak " << r.peak_ring;
  return o.str();
}

void add_receive_guidance(const acquire::ScanRecordResult& r, ScanMotion& m) {
  const std::vector<std::string> losses = scan_loss_advice(r);
  for (const std::string& l : losses) m.notes.push_back(l);
  auto append = [&](const std::string& text) { m.advice += (m.advice.empty() ? "" : "; ") + text; };
  if (!losses.empty()) append(std::to_string(r.lost_lines()) + " line(s) of the scan were lost: " + losses.front() +
                              (losses.size() > 1 ? " (and " + std::to_string(losses.size() - 1) + " other cause(s), in the notes)" : ""));
  // The scan's notes say how the frames were paired (scan_motion: ScanDirectory::frame_pairing_text).
  // The exposure lines take the pairing's skew out; what is left is the line camera's latency and
  // the frames' exposure time, both blurring a fast target.
  if (r.frames_by_timestamp && !m.usable)
    append("the frames were paired with the pulses by timestamp and placed at their exposure lines (up to " +
           fixed_decimals(r.max_exposure_offset_lines, 1) + " lines from their pulses'): check scan.line_latency_ms (the line "
           "camera's delivery latency), or use a frame camera with a trigger input");
}

nlohmann::json ScanOutcome::to_json() const {
  nlohmann::json losses = nlohmann::json::array();
  for (const ScanLoss& l : record.losses)
    losses.push_back({{"first_line", l.first_line}, {"lines", l.lines}, {"cause", l.cause}});
  return {{"scan", scan_id},
          {"directory", directory.string()},
          {"lines", record.lines},
          {"recorded_lines", record.recorded_lines},
          {"lost_lines", record.lost_lines()},
          {"losses", losses},
          {"frames", record.frames},
          {"frames_missing", record.frames_missing},
          {"frames_by_timestamp", record.frames_by_timestamp},
          {"max_frame_skew_ms", record.max_frame_skew_ms},
          {"frames_at_exposure_lines", record.frames_by_timestamp},
          {"max_exposure_offset_lines", record.max_exposure_offset_lines},
          {"peak_ring", record.peak_ring},
          {"seconds", record.seconds},
          {"status", record.status},
          {"notes", record.notes},
          {"transport", transport_json(record.transport)},
          {"loss_advice", scan_loss_advice(record)},
          {"summary", scan_summary_text(scan_id, record)},
          {"usable", motion.usable},
          {"motion", scan_motion_json(motion)}};
}

Expected<VerificationOutcome> verify_session(const std::filesystem::path& session_dir, const DaemonConfig& config) {
  auto rig = load_rig_file(config.rig_file.string());
  if (!rig) return rig.error().with_context(config.source + ": rig_file");
  auto reference = reference_calibration(*rig, config.rig_file.string());
  if (!reference) return reference.error();
  auto session = load_session_for_measurement(session_dir);
  if (!session) return session.error();
  CollectedViews c = collect_views(*session, config);
  if (c.input.views.empty())
    return Error(ErrorCode::kDegenerate, session_dir.filename().string() + ": no accepted pose to verify with (capture 1 to 3 poses)");
  c.input.frame_camera = rig->frame_camera;  // the stored calibration's frame camera sees the poses
  auto result = verify_calibration(c.input, *reference);
  if (!result) return result.error().with_context(session_dir.filename().string());
  for (const auto& q : c.qualities)
    if (!q.accepted) result->skipped.push_back({q.pose_id, q.problems.front()});
  VerificationOutcome out;
  VerificationRecord& r = out.record;
  r.session = session_dir.filename().string();
  r.rig_file = config.rig_file.string();
  r.rig_id = rig->rig_id;
  r.calibrated_utc = rig->calibration->calibrated_utc;
  r.created_utc = utc_now();
  r.software_version = software_version();
  r.result = std::move(*result);
  out.verification_json = session_dir / "verification.json";
  out.verification_html = session_dir / "verification.html";
  if (Status w = write_file_atomically(out.verification_json, verification_to_json(r).dump(2) + "\n"); !w) return w.error();
  if (Status w = write_file_atomically(out.verification_html, render_verification_html(r)); !w) return w.error();
  return out;
}

nlohmann::json VerificationOutcome::to_json() const {
  const VerificationResult& v = record.result;
  auto test = [](const VerificationTest& t) {
    return nlohmann::json{{"made", t.made}, {"statistic", t.statistic}, {"dof", t.dof}, {"p_value", t.p_value}, {"rejected", t.rejected}};
  };
  nlohmann::json moved = nullptr;
  if (v.moved)
    for (const ParameterCheck& p : v.parameters)
      if (p.name == *v.moved)
        moved = {{"name", p.name}, {"unit", p.unit}, {"shift", p.shift}, {"sigma", p.shift_sigma}, {"z", p.z}};
  return {{"session", record.session},
          {"verdict", to_string(v.verdict)},
          {"summary", v.summary},
          {"moved", moved},
          {"poses", v.views.size()},
          {"residual_test", test(v.residual_test)},
          {"drift_test", test(v.drift_test)},
          {"alpha", v.alpha},
          {"rig_file", record.rig_file},
          {"verification_json", verification_json.string()},
          {"verification_html", verification_html.string()}};
}

Expected<nlohmann::json> load_result_summary(const std::filesystem::path& session_dir) {
  auto text = read_file(session_dir / "result.json");
  if (!text) return Error(ErrorCode::kNotFound, session_dir.filename().string() + ": no result yet (run calibrate)");
  nlohmann::json j = nlohmann::json::parse(*text, nullptr, false);
  if (j.is_discarded()) return Error(ErrorCode::kParse, (session_dir / "result.json").string() + ": not valid JSON");
  return j;
}

Expected<std::string> replay_session_name(const DaemonConfig& config, const std::string& source_name) {
  std::string name;
  for (int i = 1; name.empty() || std::filesystem::exists(config.session_root / name); ++i)
    name = source_name + "-replay" + (i > 1 ? std::to_string(i) : "");
  if (Status s = check_session_name(name); !s) return s.error();
  return name;
}

Status replay_scan(const Session& session, const ScanDirectory& scan, SessionWriter& target, const DaemonConfig& config) {
  auto source = acquire::ScanReplaySource::from_scan(scan, session.manifest.capture.lines_per_capture, config.scan.first_trigger,
                                                     config.scan.trigger_every);
  if (!source) return source.error();
  acquire::BackendContext ctx;
  ctx.gpio = std::make_shared<acquire::InMemoryGpioChip>();
  ctx.scan_replay = *source;
  auto devices = RigDevices::open(replay_scan_rig(**source, session.rig), ctx, config.stereo);
  if (!devices) return devices.error().with_context("scan replay devices");
  auto w = target.begin_scan(Session::scan_id(scan), scan);
  if (!w) return w.error();
  acquire::ScanRecordOptions o;
  o.lines = (*source)->lines();
  o.trigger_every = (*source)->trigger_every();
  o.first_trigger = (*source)->first_trigger();
  o.chunk_lines = (*source)->chunk_lines();
  o.ring_chunks = static_cast<size_t>(config.scan.ring_chunks);
  // The replay line camera streams with the recorded clock (scan_replay.h): free running at the
  // recorded line rate, or LineStart with the recording's divider and travel per pulse (the
  // recorded line times stand in for the encoder's pulses).
  ScanConfig replay_config = config.scan;
  if (scan.clock.kind == LineClock::Kind::kEncoder) {
    replay_config.line_clock = ScanConfig::LineClock::kEncoder;
    replay_config.encoder.trigger = acquire::TriggerSource::kLine0;
    replay_config.encoder.divider = scan.clock.encoder_divider;
    replay_config.encoder.um_per_tick = scan.clock.metres_per_tick * 1e6;
  } else {
    replay_config.line_clock = ScanConfig::LineClock::kFreeRunning;
    if (scan.clock.line_rate_hz > 0) replay_config.line_rate_hz = scan.clock.line_rate_hz;
  }
  bool restored = true;
  auto recorded = (*devices)->record_scan(*w, o, replay_config, restored);
  if (!recorded) return recorded.error();
  const auto ranges = [](const std::vector<ScanLoss>& losses) {
    std::vector<std::pair<int, int>> r;
    for (const ScanLoss& l : losses) r.emplace_back(l.first_line, l.lines);
    return r;
  };
  if (recorded->status != "complete" || recorded->lines != scan.lines || ranges(recorded->losses) != ranges(scan.lost) ||
      recorded->frames != static_cast<int>(scan.triggers.size()))
    return Error(ErrorCode::kInternal, "the replay recorded " + std::to_string(recorded->lines) + " lines with " +
                                           std::to_string(recorded->losses.size()) + " lost range(s) and " +
                                           std::to_string(recorded->frames) + " frame(s), status '" + recorded->status +
                                           "'; the recording has " + std::to_string(scan.lines) + " lines, " +
                                           std::to_string(scan.lost.size()) + " lost range(s) and " +
                                           std::to_string(scan.triggers.size()) +
                                           " frame(s) (a machine too busy for the recorded line rate: replay again)");
  return Status::ok();
}

Expected<nlohmann::json> replay_session(const std::filesystem::path& source, const std::filesystem::path& target,
                                        const DaemonConfig& config) {
  auto session = load_session(source);
  if (!session) return session.error();
  acquire::BackendContext ctx;
  ctx.gpio = std::make_shared<acquire::InMemoryGpioChip>();
  ctx.replay = acquire::ReplaySource::from_session(*session);  // recorded sequences and timing
  if (Status s = ctx.replay->check(); !s) return s.error();
  auto devices = RigDevices::open(replay_rig(*session), ctx, config.stereo);
  if (!devices) return devices.error().with_context("replay devices");
  SessionManifest m = session->manifest;
  m.software_version.clear();
  m.created_utc.clear();
  auto writer = SessionWriter::create(target, m, session->rig, session->pattern);
  if (!writer) return writer.error();
  for (const auto& p : session->poses) {
    auto pair = (*devices)->capture();
    if (!pair) return pair.error().with_context("replaying pose " + p.id);
    // The recorded timing travels with the images.
    if (Status s = writer->add_pose(p, pair->frame.image, pair->line.image); !s) return s.error();
  }
  for (const ScanDirectory& scan : session->scans)
    if (Status s = replay_scan(*session, scan, *writer, config); !s) return s.error().with_context("replaying scan " + Session::scan_id(scan));
  if (const auto discarded = load_discarded(source); !discarded.empty())
    if (Status s = store_discarded(target, discarded); !s) return s.error();
  auto outcome = calibrate_session(target, config, /*update_rig=*/false);
  if (!outcome) return outcome.error();
  nlohmann::json j = outcome->to_json();
  j["replayed_from"] = source.filename().string();
  return j;
}

}  // namespace lscal::daemon

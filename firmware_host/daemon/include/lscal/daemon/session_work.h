// The work the daemon does with sessions, mostly on its worker thread: sessions in the session
// root, one capture (the rig's stereo pair into the session, measured and judged), discarding a
// pose, the session's progress, one scan (recorded into the session, then checked), calibration
// and replay. Built on the session format (session.h), the pose measurement shared with `lscal
// calibrate` (pose_measurement.h), guidance (guidance.h), the calibration with bad-view rejection,
// results and report (view_rejection.h, result_io.h, report.h) and the scans' motion
// (scan_motion.h). Every function returns its result; nothing here touches the event loop
// or the daemon's state, so each can be run and tested on its own.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "lscal/acquire/scan_recorder.h"
#include "lscal/acquire/scan_scene_renderer.h"
#include "lscal/acquire/stereo_capture.h"
#include "lscal/calib/estimate/guidance.h"
#include "lscal/calib/model/pattern.h"
#include "lscal/calib/session/result_io.h"
#include "lscal/calib/session/scan_motion.h"
#include "lscal/calib/session/session.h"
#include "lscal/calib/session/verification_io.h"
#include "lscal/calib/simulate/simulation.h"
#include "lscal/daemon/config.h"
#include "lscal/daemon/rig_devices.h"

namespace lscal::daemon {

// --- Sessions in the session root -----------------------------------------------------------

// Before the daemon serves: a simulated rig's rig file written from `truth` if there is none (frame
// camera known, line camera not), the rig file loaded (a bad one stops the daemon), the session
// root created. Errors name the config file's key.
Status prepare_rig_file_and_session_root(const DaemonConfig& config, const SimulatedRig* truth);

// SESSION_ROOT/name for a name from a request: a checked name, and never a symbolic link (which
// could lead out of the session root). `must_exist`: also a directory that exists.
Expected<std::filesystem::path> session_path(const DaemonConfig& config, const std::string& name, bool must_exist);

// Refuses when the session root has less than min_free_mb free.
Status check_free_space(const DaemonConfig& config);

// A new session in `dir` (which must not exist), its manifest describing the rig's devices.
Expected<std::shared_ptr<SessionWriter>> create_session(const std::filesystem::path& dir, const DaemonConfig& config,
                                                        const RigDevices& devices, const Pattern& pattern);
// The session in `dir` continued after a crash or restart: the journal's complete lines are the
// session (a torn last line is dropped); pose ids continue after the last one.
Expected<std::shared_ptr<SessionWriter>> resume_session(const std::filesystem::path& dir);

// The verdict on one pose, published right after its capture.
struct PoseQuality {
  std::string pose_id;
  bool accepted = false;
  bool pattern_found = false;  // every marker identified and a pose from them
  int markers = 0, markers_expected = 0;
  int edges = 0, edges_expected = 0;
  double sync_skew_us = 0.0;
  std::vector<std::string> problems;  // plain language; empty when accepted

  nlohmann::json to_json() const;
};

// When a camera's exposure started, on the host's monotonic clock: its own buffer timestamp when
// that is on the host clock (V4L2 and the simulated cameras: at most 10 s before the buffer
// completed on the host), else the trigger's time when the camera exposes on the trigger, else the
// buffer's host completion time. A GigE camera's own clock (the Aravis fake's, or a real camera's
// without PTP) is not the host's, so its timestamps cannot be compared with the other camera's.
int64_t exposure_on_host_clock(int64_t device_ns, int64_t host_ns, int64_t trigger_ns, bool exposes_on_trigger);

// Frame-vs-line sync skew of a pair, microseconds: frame exposure minus line exposure, both from
// exposure_on_host_clock().
double sync_skew_us(int64_t line_exposure_ns, int64_t frame_exposure_ns);

// Measures a stored pose (cached detections reused, new ones stored) and judges it.
PoseQuality measure_stored_pose(const Session& session, const PoseRecord& pose, const DaemonConfig& config);

// Discarded poses stay on disk (the journal is append-only); their ids are listed in
// SESSION/discarded.json, which the daemon's calibration honours.
inline constexpr const char* kDiscardedFile = "discarded.json";
std::set<std::string> load_discarded(const std::filesystem::path& session_dir);
Status store_discarded(const std::filesystem::path& session_dir, const std::set<std::string>& ids);

// How far the session is: good poses so far and the guidance for the next one (needs 3 good poses
// for an estimate to evaluate the bound at).
struct SessionProgress {
  int poses = 0;
  int accepted = 0;
  std::optional<Guidance> guidance;
  bool enough = false;
  std::string advice;

  nlohmann::json to_json() const;
};
Expected<SessionProgress> evaluate_progress(const Session& session, const DaemonConfig& config);
// The same for the session on disk in `session_dir`.
Expected<SessionProgress> session_progress(const std::filesystem::path& session_dir, const DaemonConfig& config);

// --- One capture: Capturing (pair, store), then Measuring ------------------------------------

// Stores `pair` as pose `pose_id`: its timing, sync skew and cameras, and both images, durable
// when this returns. kNoSpace: the session root is full, and nothing of the pose was left behind.
Status store_pose(SessionWriter& writer, const RigDevices& devices, const std::string& pose_id,
                  const acquire::StereoPair& pair);

struct MeasuredPose {
  PoseQuality quality;
  std::optional<SessionProgress> progress;  // unset when the progress could not be evaluated
  nlohmann::json view;                      // what the operator sees of it (pose_view.h)
};
// Measures and judges the stored pose `pose_id`, and the session's progress with it.
// `frame_image`: the pose's frame image as stored, for the view (not decoded again).
Expected<MeasuredPose> measure_new_pose(const std::filesystem::path& session_dir, const std::string& pose_id,
                                        const DaemonConfig& config, const cv::Mat& frame_image);

// Marks the session's last pose not yet discarded as discarded; returns its id.
Expected<std::string> discard_last_pose(const SessionWriter& writer);

struct CalibrationOutcome {
  SessionResult result;
  std::vector<ScanMotion> motions;  // one per scan of the session, through the new calibration
  std::filesystem::path result_json;
  std::filesystem::path report_html;
  bool rig_updated = false;
  std::string rig_message;

  nlohmann::json to_json() const;
};

// Calibrates the session in `session_dir`: result.yaml/json and report.html written atomically
// beside it, and, when the session holds scans, the motion of each through the new calibration
// (scan_motion.h, as lscal calibrate computes it: a motion section per scan in the report,
// SESSION/rectified-ID.png, and the summary's "motions"); the rig file (config.rig_file) updated only if `update_rig` and the quality checks pass.
Expected<CalibrationOutcome> calibrate_session(const std::filesystem::path& session_dir, const DaemonConfig& config,
                                               bool update_rig);

// --- Scans (lscalctl scan) -------------------------------------------------------------------

// The next scan id of the session: s001, s002, ... (after the highest in SESSION/scans).
std::string next_scan_id(const std::filesystem::path& session_dir);

// What the scan's record says it is: the line camera's width and significant bits, the line clock
// of its scan configuration (RigDevices::scan_line_camera(scan).scan_line_clock(): a time clock
// at line_rate_hz, or the encoder's), the chessboard. Errors: a configuration without a clock.
Expected<ScanDirectory> scan_description(const RigDevices& devices, const ScanConfig& scan, const ChessboardTarget& board);

// One scan's recording (Scanning): the simulated conveyor (`conveyor`, the simulated rig only;
// nullptr on a real rig) carries its chessboard past the rig meanwhile; the scan's record says what
// it is (scan_description(): the conveyor's board, else config.board); the line camera streams
// free running at config.line_rate_hz or line-triggered by the encoder, with a frame every config.trigger_every lines from config.first_trigger, in
// chunks of config.chunk_lines through a ring of config.ring_chunks. A failure says whether the
// devices were lost (the cameras refused or did not come back from the scan: reopen them).
struct RecordedScan {
  std::filesystem::path directory;  // SESSION/scans/ID
  acquire::ScanRecordResult record;
};
struct ScanFailure {
  Error error;
  bool devices_lost = false;
};
std::variant<RecordedScan, ScanFailure> record_session_scan(SessionWriter& writer, RigDevices& devices,
                                                           acquire::ConveyorRenderer* conveyor, const std::string& scan_id,
                                                           int lines, const ScanConfig& config);

// The simulated conveyor's truth as status shows it (status "truth"."conveyor"): V (mm per line),
// the speed, the along- and across-track pixel sizes; for a time clock the line rate for square
// pixels and the line rate; for an encoder clock the along-track travel per encoder pulse, the
// divider, the travel per pulse and the divider for square pixels (the speed: the belt's mean).
// Unset when the scene gives no motion outputs.
std::optional<nlohmann::json> conveyor_truth_json(const ScanScene& scene, const SimulationConfig& simulation);

// The scan's motion checked right after the recording, through the rig file's calibration (with
// its covariance, so V's sigma covers the static calibration): whether it was usable and how to move
// the target; the rectified scan in SESSION/rectified-ID.png. A rig without a line-scan calibration
// yet: not usable, the advice says to calibrate the static poses first.
ScanMotion check_scan(const std::filesystem::path& session_dir, const std::string& scan_id, const DaemonConfig& config);

// A scan motion as the protocol shows it: usable, problems, advice, frames used, V, the along- and
// across-track pixel sizes, the square-pixel line rate (each with sigma), shear, the rectified image.
nlohmann::json scan_motion_json(const ScanMotion& motion);

// The line camera's transport counters after a scan (acquire::TransportStats) as the protocol
// shows them: buffers completed and failed, underruns, missing frames and packets, resends, socket
// drops, the receive path, the stream and receive threads' scheduling, the socket buffer.
nlohmann::json transport_json(const acquire::TransportStats& transport);

// The scan's losses by cause, one line each with its lines, their ranges (the first few) and what
// to do about it (e.g. an underrun: the receive side fell behind); empty when nothing was lost.
std::vector<std::string> scan_loss_advice(const acquire::ScanRecordResult& record);

// One line for the journal and lscalctl: status, lines recorded and lost by cause, frames (triggered,
// or paired by timestamp with the largest skew), the transport counters and threads, seconds.
std::string scan_summary_text(const std::string& scan_id, const acquire::ScanRecordResult& record);

// The guidance "last scan usable?" about the receive side (after check_scan): the lines lost by
// cause with what to do (notes, and the advice), and for a streaming frame camera whose scan is not
// usable what to check (the line camera's latency) or use (a triggered frame camera). The motion's
// notes say how the frames were paired (scan_motion, from the recorded trigger lines).
void add_receive_guidance(const acquire::ScanRecordResult& record, ScanMotion& motion);

struct ScanOutcome {
  std::string scan_id;
  std::filesystem::path directory;
  acquire::ScanRecordResult record;
  ScanMotion motion;

  // lines, recorded, losses (range, cause) and loss_advice, frames (frames_by_timestamp,
  // max_frame_skew_ms), status, transport, summary (scan_summary_text), the motion check
  nlohmann::json to_json() const;
};

// --- Verification (lscal verify) -------------------------------------------------------------

struct VerificationOutcome {
  VerificationRecord record;
  std::filesystem::path verification_json;
  std::filesystem::path verification_html;

  nlohmann::json to_json() const;  // verdict, summary, moved parameter, tests, files
};

// Tests the session's accepted poses against the calibration in the rig file (config.rig_file) and
// its covariance, as `lscal verify SESSION --rig RIG` does (verification.h); writes
// verification.json and verification.html beside the session. Fails on a rig file without a
// calibration or a session without a usable pose; a rig file without covariance gives the verdict
// cannot-test with its reason.
Expected<VerificationOutcome> verify_session(const std::filesystem::path& session_dir, const DaemonConfig& config);

// The summary of a result.json on disk (for `result` on an old session).
Expected<nlohmann::json> load_result_summary(const std::filesystem::path& session_dir);

// --- Replay ----------------------------------------------------------------------------------

// The first of NAME-replay, NAME-replay2, ... not in the session root.
Expected<std::string> replay_session_name(const DaemonConfig& config, const std::string& source_name);

// Replays the recorded scan `scan` of `session` into `target` (a scan of the same id) as a live scan
// records: RigDevices::record_scan and acquire's record_scan, the lines streamed by a replay line
// camera in the recorded buffers, with the recorded sequence numbers, times and losses, the frames
// delivered at their trigger lines by a replay frame camera (acquire/scan_replay.h). The replayed
// scan has the recorded chunks, frames and lost ranges; a replay that lost other lines (a machine
// too busy for the recorded line rate) or frames fails, naming both.
Status replay_scan(const Session& session, const ScanDirectory& scan, SessionWriter& target, const DaemonConfig& config);

// Replays the recorded session `source` into the new session `target`: acquire's replay cameras
// deliver the recorded pairs through the same stereo capture, and the result comes from the same
// measurement and calibration as live captures (the rig file is not updated). The session's scans
// replay through the replay cameras and the scan recorder (replay_scan), so the replayed
// calibration computes the same motion as live. The result summary plus `replayed_from`.
Expected<nlohmann::json> replay_session(const std::filesystem::path& source, const std::filesystem::path& target,
                                        const DaemonConfig& config);

}  // namespace lscal::daemon

// lscald's configuration (YAML; config/simulated.yaml is the embedded default, config/rig.example.yaml
// the commented one for real hardware). Everything is validated at start; errors name the file and
// the key, e.g. "lscald.yaml: quality.max_sync_skew_us: must be > 0".
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "lscal/acquire/factory.h"
#include "lscal/acquire/stereo_capture.h"
#include "lscal/calib/core/expected.h"
#include "lscal/calib/estimate/guidance.h"
#include "lscal/calib/model/calibration_targets.h"
#include "lscal/calib/simulate/render.h"
#include "lscal/calib/session/result_io.h"

namespace lscal::daemon {

struct ControlConfig {
  std::filesystem::path socket = "/run/lscal/lscald.sock";
  std::string group;           // empty: the daemon's own group
  unsigned mode = 0660;        // of the socket file
  // Peers allowed besides the daemon's own uid and root: members of `group` (by gid).
  size_t max_request_bytes = 64 * 1024;  // a longer line is refused and the client dropped
  int max_clients = 16;
  // Per connection: requests beyond this rate (a burst of one second's worth is allowed) get a
  // `rate_limited` error and are not executed.
  int max_requests_per_s = 50;
};

// The web console (web_console.h, docs/daemon.md "Web console"): off unless `web.enabled`.
struct WebConfig {
  bool enabled = false;
  // IPv4 address and port to listen on; 0.0.0.0 is every interface (a phone on the rig's network).
  // Port 0: any free port (the log and `status` say which). Under systemd, a socket passed by
  // lscald-web.socket is used instead (the unit keeps its private network).
  std::string address = "127.0.0.1";
  int port = 8080;
  std::filesystem::path token_file;  // the operator token (0600); default: web-token beside rig_file
  std::filesystem::path assets;      // the page's files; default: those installed with lscald
  // Host names the page may be reached by, besides IPv4 literals and localhost (DNS rebinding).
  std::vector<std::string> hostnames;
  size_t max_request_bytes = 16 * 1024;  // a request's body (headers: 8 KiB)
  int max_requests_per_s = 20;           // per connection, a burst of one second's worth
  int max_clients = 64;                  // connections, event streams included
  int session_hours = 12;                // how long an operator login lasts
};

// Per-pose quality thresholds applied at once after each capture (a pose failing them is kept in the
// session, marked rejected in the journal note, and left out of the calibration).
struct PoseQualityConfig {
  double max_sync_skew_us = 2000.0;   // |frame - line| buffer timestamp difference
  // Off: a pose with at least four unambiguously identified markers is used, the missing ones
  // named (an operator's hand over a marker costs that marker, not the pose).
  bool require_all_markers = false;
};

// The simulated rig: truth, the simulated operator (guided_operator.h), renderer settings.
struct SimulationConfig {
  bool enabled = false;
  // `operator: guided` (true): follow the guidance's advice, the list below only until it can
  // advise; `operator: list` (false): show the list in order.
  bool guided = true;
  std::vector<int> poses = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};  // paper_pose() indices, shown in order
  double jitter_translation_mm = 2.0;  // hand-held jitter of a guided operator (sigma per axis)
  double jitter_rotation_deg = 0.5;
  RenderOptions render;       // seed advances per capture
  double line_f_px = 5000.0;  // the simulated truth (paper_rig() unless overridden)
  double line_v0_px = 1024.0;
  double line_k1 = 0.001;     // paper model k1 (kPaperK)
  // The conveyor that carries the chessboard past the rig during `lscalctl scan`
  // (acquire/scan_scene_renderer.h ConveyorRenderer): its speed and its direction in the line
  // camera's frame (x: across the view plane; normalised). The target's travel per line is
  // speed / scan.line_rate_hz.
  double conveyor_speed_mm_per_s = 800.0;
  std::array<double, 3> conveyor_direction = {0.995, 0.05, 0.087};
  // The belt's speed varies by +-speed_variation (relative) around conveyor_speed_mm_per_s with
  // this period (acquire/simulated_conveyor.h BeltMotion; 0: constant). It moves an encoder scan's
  // target, whose lines its encoder triggers (a free-running scan's lines stay at the mean speed).
  double conveyor_speed_variation = 0.0;
  double conveyor_variation_period_s = 1.0;
};

// A scan's encoder (`scan: { line_clock: encoder, encoder: {...} }`): the camera input its pulses
// reach and what one pulse is.
struct ScanEncoderConfig {
  acquire::TriggerSource trigger = acquire::TriggerSource::kLine1;  // Line0..2: the input the encoder is wired to
  int divider = 1;            // a line every `divider` encoder pulses
  double um_per_tick = 0.0;   // belt travel per encoder pulse (micrometres); required
};

// `lscalctl scan` (acquire/scan_recorder.h): the line camera streams -- free running at
// line_rate_hz, or line-triggered by an encoder (TriggerSelector LineStart) -- while the frame
// camera is triggered every trigger_every lines (a streaming frame camera: the frame nearest each
// pulse in time, within max_frame_skew_ms); the target is a chessboard.
struct ScanConfig {
  enum class LineClock { kFreeRunning, kEncoder };
  LineClock line_clock = LineClock::kFreeRunning;  // YAML: free_running | encoder
  ScanEncoderConfig encoder;      // line_clock encoder
  int lines = 600;                // lscalctl scan's default (--lines N)
  double line_rate_hz = 2000.0;   // free running: lines per second (the camera's frame rate: line_rate_hz / lines_per_capture)
  int trigger_every = 100;        // a frame every N lines
  int first_trigger = 50;         // the first frame's line
  int chunk_lines = 256;          // lines per chunk on disk
  int ring_chunks = 8;            // chunks waiting for the disk (bounded memory)
  // zlib level of the chunks' PNGs: 1 compresses, 0 stores them (ScanRecordOptions::chunk_compression;
  // docs/acquire.md "Measured figures": for line rates the encoder cannot keep up with).
  int chunk_compression = 1;
  // A frame camera that streams (external_trigger: false, e.g. V4L2): each pulse takes the frame
  // nearest in time, at most this far from it (ms; 0: one frame period of its negotiated rate).
  double max_frame_skew_ms = 0.0;
  // The line camera's delivery latency (ms): a buffer's arrival after its last line's exposure
  // (ScanRecordOptions::line_latency). A streaming frame camera's frames are placed at the scan line
  // exposed at their time: from the camera's buffer timestamps where they are on a host clock, else
  // from the least-delayed arrivals less this.
  double line_latency_ms = 0.0;
  ChessboardTarget board{9, 6, 0.02};  // the scanned target (square in metres; YAML: square_mm)
  int max_lines = 200000;         // --lines is refused above this

  // The line camera's configuration during a scan, from its capture configuration (static poses
  // keep that one): free running at line_rate_hz (frame rate line_rate_hz / lines_per_capture,
  // AcquisitionLineRate too when the capture configuration sets one), or LineStart on
  // encoder.trigger with the encoder's divider and travel per pulse. Its scan_line_clock() is
  // the clock the scan records.
  acquire::LineScanConfig line_camera(const acquire::LineScanConfig& capture) const;
};

struct DaemonConfig {
  std::string source;                       // file name for messages
  std::filesystem::path directory;          // relative paths are resolved against this
  ControlConfig control;
  WebConfig web;
  std::filesystem::path session_root = "/var/lib/lscal/sessions";
  std::filesystem::path rig_file = "/var/lib/lscal/rig.yaml";
  std::filesystem::path pattern_file;
  std::string rig_id = "lscal-rig";
  acquire::RigConfig devices;               // the `devices` block, parsed by acquire's factory
  acquire::StereoCaptureOptions stereo;
  PoseQualityConfig pose_quality;
  QualityOptions quality;                   // the calibration's quality checks (result_io.h)
  GuidanceOptions guidance;                 // targets for "enough"
  bool auto_calibrate = true;               // calibrate as soon as guidance says enough
  bool l1_at_high_v = false;                // which end of the sensor sees L1
  int watchdog_ms_fallback = 0;             // feed interval when WATCHDOG_USEC is absent (0: none)
  uint64_t min_free_bytes = 64ull << 20;    // refuse captures below this free space in session_root
  ScanConfig scan;
  SimulationConfig simulation;
};

Expected<DaemonConfig> parse_daemon_config(const std::string& yaml_text, const std::string& source_name,
                                           const std::filesystem::path& directory);
Expected<DaemonConfig> load_daemon_config(const std::filesystem::path& path);

}  // namespace lscal::daemon

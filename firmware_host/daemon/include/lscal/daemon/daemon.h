// lscald: the state machine of state_machine.h driving the rig's devices and the session work.
//
// One event loop (event_loop.h) serves the control server (control_server.h), the web console when
// it is enabled (web_console.h), the signals and a
// 50 ms timer (watchdog, the LED's timed patterns, device recovery); one worker thread does the
// capture, measurement, calibration and replay work of session_work.h, whose results come back to
// the loop as tasks; one small thread waits on the capture button. So every piece of daemon state
// is touched by the loop thread only.
//
// Each request is one handler (kRequestHandlers in daemon.cc), whichever frontend it came from
// (frontend.h): the state table allows or refuses it first, and the handler returns its reply, or
// kReplyLater when the work it started replies.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "lscal/acquire/factory.h"
#include "lscal/acquire/scan_scene_renderer.h"
#include "lscal/acquire/status_led.h"
#include "lscal/calib/model/pattern.h"
#include "lscal/calib/session/session.h"
#include "lscal/calib/simulate/simulation.h"
#include "lscal/daemon/config.h"
#include "lscal/daemon/control_server.h"
#include "lscal/daemon/event_loop.h"
#include "lscal/daemon/frontend.h"
#include "lscal/daemon/guided_operator.h"
#include "lscal/daemon/protocol.h"
#include "lscal/daemon/rig_devices.h"
#include "lscal/daemon/sd_notify.h"
#include "lscal/daemon/session_work.h"
#include "lscal/daemon/state_machine.h"
#include "lscal/daemon/web_console.h"

namespace lscal::daemon {

class Daemon {
 public:
  // Loads the pattern and rig file, opens the control socket (refused when another daemon
  // listens on it) and the devices. The caller must have blocked the daemon's signals in every
  // thread (block_daemon_signals()) before any thread is started.
  static Expected<std::unique_ptr<Daemon>> create(DaemonConfig config, Notifier notifier);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Serves until a shutdown request or SIGTERM/SIGINT; sends READY=1 first.
  Status run();

  // Thread-safe: runs `task` on the loop thread (tests use it to stall the loop).
  void post(std::function<void()> task);
  void request_shutdown();
  DaemonState state() const { return state_.load(); }
  // The simulated and in-memory devices' shared objects (tests press the in-memory button with it).
  const acquire::BackendContext& backend_context() const { return context_; }

 private:
  // Where a deferred reply goes.
  struct PendingReply {
    Frontend* frontend;
    ClientId client;
    nlohmann::json id;
  };
  using Later = std::optional<PendingReply>;  // unset: nobody waits for the result
  // A handler's reply now, or kReplyLater.
  using Reply = std::optional<Expected<nlohmann::json>>;
  static constexpr std::nullopt_t kReplyLater = std::nullopt;
  using RequestHandler = Reply (Daemon::*)(const Request& request, const PendingReply& from);
  struct RequestEntry {
    Operation operation;
    RequestHandler handler;
  };
  static const RequestEntry kRequestHandlers[];

  // What a capture's work needs, taken on the loop thread.
  struct CaptureJob {
    Later reply;
    std::shared_ptr<SessionWriter> writer;
    RigDevices* devices;
    std::shared_ptr<GuidedOperator> scene_operator;  // the simulated rig only
    std::string pose_id;
  };
  enum class CaptureStep { kPair, kStore, kMeasure };
  // What a scan's work needs, taken on the loop thread.
  struct ScanJob {
    Later reply;
    std::shared_ptr<SessionWriter> writer;
    RigDevices* devices;
    std::shared_ptr<acquire::ConveyorRenderer> conveyor;  // the simulated rig only
    std::string scan_id;
    int lines = 0;
  };

  Daemon(DaemonConfig config, Notifier notifier);
  Status open_devices();
  void start_button_thread();
  void stop_button_thread();
  void button_loop();

  // The loop's event sources.
  void on_request(Frontend& from, ClientId client, const Request& request);
  void on_signal(int signo);
  void on_tick();
  void on_button_press();

  // Requests.
  Reply on_status(const Request& request, const PendingReply& from);
  Reply on_watch(const Request& request, const PendingReply& from);
  Reply on_shutdown(const Request& request, const PendingReply& from);
  Reply on_new_session(const Request& request, const PendingReply& from);
  Reply on_capture(const Request& request, const PendingReply& from);
  Reply on_discard_last(const Request& request, const PendingReply& from);
  Reply on_calibrate(const Request& request, const PendingReply& from);
  Reply on_result(const Request& request, const PendingReply& from);
  Reply on_replay(const Request& request, const PendingReply& from);
  Reply on_view(const Request& request, const PendingReply& from);
  Reply on_web_token(const Request& request, const PendingReply& from);
  Reply on_verify(const Request& request, const PendingReply& from);
  Reply on_scan(const Request& request, const PendingReply& from);

  // Work: started on the loop, run on the worker (the *_work functions, which read only what they
  // are given and the config), finished on the loop.
  void start_capture(Later reply, const char* origin);
  EventLoop::Task capture_work(const CaptureJob& job);
  void on_pose(const Later& reply, const MeasuredPose& pose, const std::optional<OperatorMove>& moved);
  // The one place a failed capture decides what comes next: Armed again, or Fault.
  void on_capture_failed(const Later& reply, const std::string& pose_id, CaptureStep step, const Error& error);
  void on_discarded(const Later& reply, const std::string& pose_id, const Expected<SessionProgress>& progress);
  void start_calibration(Later reply, const char* origin);
  void on_calibrated(const Later& reply, const Expected<CalibrationOutcome>& outcome);
  void on_replayed(const Later& reply, DaemonState back_to, const Expected<nlohmann::json>& result);
  EventLoop::Task scan_work(const ScanJob& job);
  // `device`: the cameras did not come back from the scan (Fault, reopened with back-off).
  void on_scan_failed(const Later& reply, const std::string& scan_id, const Error& error, bool device);
  void on_scanned(const Later& reply, const ScanOutcome& outcome);
  void start_verification(Later reply, const char* origin);
  void on_verified(const Later& reply, const Expected<VerificationOutcome>& outcome);
  void reply_later(const Later& reply, const Expected<nlohmann::json>& result);

  void set_state(DaemonState state, const std::string& detail = "");
  // `device`: a device was lost; the loop then re-opens the devices with back-off and, once they
  // are back, returns to Armed (the session kept) or Idle. Other faults wait for new-session.
  void enter_fault(const Error& error, bool device = false);
  void try_recover(int64_t now_ns);
  void show(acquire::LedPattern pattern, int hold_ms = 0);
  // SESSION/report.html for the web console (a session of the session root, never a link).
  Expected<std::string> report_html(const std::string& session) const;
  void publish(const std::string& event, const nlohmann::json& data);
  nlohmann::json status_json() const;

  DaemonConfig config_;
  Notifier notifier_;
  Pattern pattern_;
  std::optional<SimulatedRig> truth_;
  acquire::BackendContext context_;
  std::shared_ptr<GuidedOperator> operator_;  // the simulated rig only; moved by the worker thread
  std::shared_ptr<acquire::ConveyorRenderer> conveyor_;  // the simulated rig only: the moving target of scans
  std::optional<nlohmann::json> conveyor_truth_;        // its V, pixel sizes and line rate (status "truth")
  std::unique_ptr<RigDevices> devices_;

  std::unique_ptr<EventLoop> loop_;
  std::unique_ptr<ControlServer> server_;
  std::unique_ptr<WebConsole> web_;  // web.enabled only
  std::unique_ptr<Worker> worker_;
  std::thread button_thread_;
  std::atomic<bool> stop_button_{false};

  std::atomic<DaemonState> state_{DaemonState::kIdle};
  std::optional<Error> fault_;
  std::shared_ptr<SessionWriter> writer_;
  std::string session_name_;
  std::optional<PoseQuality> last_pose_;
  std::optional<SessionProgress> progress_;
  std::optional<OperatorMove> last_move_;
  std::optional<nlohmann::json> last_result_;  // summary of the current session's last calibration
  std::optional<nlohmann::json> last_view_;    // the current session's last pose as `view` shows it
  std::optional<nlohmann::json> last_scan_;    // the current session's last scan (lines, losses, motion check)
  bool verify_session_ = false;  // new-session --verify: each accepted pose is verified
  std::optional<nlohmann::json> last_verification_;  // the current session's last verdict
  std::optional<Verdict> last_verdict_;
  acquire::LedPattern led_base_ = acquire::LedPattern::kOff;
  int64_t led_restore_at_ns_ = 0;
  int64_t last_watchdog_ns_ = 0;
  int64_t recover_at_ns_ = 0;  // 0: no device recovery pending
  int recover_delay_ms_ = 0;
  int recover_attempts_ = 0;
};

// Blocks the signals the loop takes through its signalfd, in the calling thread (and the threads it
// starts later), and ignores SIGPIPE.
void block_daemon_signals();

}  // namespace lscal::daemon

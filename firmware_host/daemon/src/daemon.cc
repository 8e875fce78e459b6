#include "lscal/daemon/daemon.h"

#include <signal.h>

#include <algorithm>
#include <cstring>
#include <iostream>

#include "lscal/acquire/calib_scene_renderer.h"
#include "lscal/acquire/capture.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/calib/core/file_io.h"

namespace lscal::daemon {
namespace {

constexpr int64_t kMs = 1000000;
constexpr std::chrono::milliseconds kTick{50};  // the loop's timer: watchdog, LED holds, recovery
constexpr int kErrorHoldMs = 2000;              // the LED's error pattern after a failed pose or calibration
// Re-opening lost devices: first after kRecoverFirstMs, then doubling up to kRecoverMaxMs, so a
// camera that stays away costs one open attempt every half minute.
constexpr int kRecoverFirstMs = 500;
constexpr int kRecoverMaxMs = 30000;
const std::vector<int> kDaemonSignals = {SIGTERM, SIGINT, SIGHUP};

void log(const std::string& line) { std::cerr << line << std::endl; }  // journald takes stderr

nlohmann::json error_json(const Error& e) { return {{"code", to_string(e.code)}, {"message", e.message}}; }

}  // namespace

// One entry per request: adding a request is a handler and a line here (plus its command in
// protocol.cc and its column in the state table).
const Daemon::RequestEntry Daemon::kRequestHandlers[] = {
    {Operation::kStatus, &Daemon::on_status},
    {Operation::kWatch, &Daemon::on_watch},
    {Operation::kShutdown, &Daemon::on_shutdown},
    {Operation::kNewSession, &Daemon::on_new_session},
    {Operation::kCapture, &Daemon::on_capture},
    {Operation::kDiscardLast, &Daemon::on_discard_last},
    {Operation::kCalibrate, &Daemon::on_calibrate},
    {Operation::kResult, &Daemon::on_result},
    {Operation::kReplay, &Daemon::on_replay},
    {Operation::kView, &Daemon::on_view},
    {Operation::kWebToken, &Daemon::on_web_token},
    {Operation::kVerify, &Daemon::on_verify},
    {Operation::kScan, &Daemon::on_scan},
};

void block_daemon_signals() {
  sigset_t set;
  sigemptyset(&set);
  for (int s : kDaemonSignals) sigaddset(&set, s);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  ::signal(SIGPIPE, SIG_IGN);
}

Daemon::Daemon(DaemonConfig config, Notifier notifier) : config_(std::move(config)), notifier_(std::move(notifier)) {}

Expected<std::unique_ptr<Daemon>> Daemon::create(DaemonConfig config, Notifier notifier) {
  std::unique_ptr<Daemon> d(new Daemon(std::move(config), std::move(notifier)));
  const DaemonConfig& c = d->config_;
  auto pattern = load_pattern(c.pattern_file.string());
  if (!pattern) return pattern.error().with_context(c.source + ": pattern_file");
  d->pattern_ = std::move(*pattern);

  if (c.simulation.enabled) d->truth_ = simulated_truth(c.simulation, d->pattern_);
  if (Status s = prepare_rig_file_and_session_root(c, d->truth_ ? &*d->truth_ : nullptr); !s) return s.error();

  auto loop = EventLoop::create();
  if (!loop) return loop.error();
  d->loop_ = std::move(*loop);
  Daemon* self = d.get();
  auto server = ControlServer::open(c.control, c.source, *d->loop_, [self](ClientId client, const Request& request) {
    self->on_request(*self->server_, client, request);
  });
  if (!server) return server.error();
  d->server_ = std::move(*server);
  if (c.web.enabled) {
    auto web = open_web_console(c.web, c.source, *d->loop_, [self](ClientId client, const Request& request) {
      self->on_request(*self->web_, client, request);
    }, std::bind_front(&Daemon::report_html, self));
    if (!web) return web.error();
    d->web_ = std::move(*web);
  }
  if (Status s = d->open_devices(); !s) return s.error();
  if (Status s = d->loop_->add_timer(kTick, std::bind_front(&Daemon::on_tick, self)); !s) return s.error();
  if (Status s = d->loop_->add_signals(kDaemonSignals, std::bind_front(&Daemon::on_signal, self)); !s) return s.error();
  d->worker_ = std::make_unique<Worker>(*d->loop_);
  d->show(acquire::LedPattern::kOff);
  return d;
}

Daemon::~Daemon() {
  worker_.reset();  // the running job finishes first: it uses the devices and the session
  stop_button_thread();
  devices_.reset();
  web_.reset();
  server_.reset();
}

Status Daemon::open_devices() {
  // The context lives as long as the daemon: a re-open after a lost device finds the same
  // simulated hardware (the GPIO lines, the operator's pose, a simulated GigE camera that was
  // unplugged) as real hardware would be the same.
  if (!context_.gpio) {
    context_.gpio = std::make_shared<acquire::InMemoryGpioChip>();
    if (truth_) {
      // The calibration poses the operator holds, and the conveyor that carries the chessboard
      // past the rig during a scan (rendered at the first scan).
      conveyor_ = simulated_conveyor(config_, *truth_, std::make_shared<acquire::CalibSceneRenderer>(*truth_, config_.simulation.render),
                                     context_.gpio);
      context_.renderer = conveyor_;
      conveyor_truth_ = conveyor_truth_json(conveyor_->scene(), config_.simulation);
      operator_ = std::make_shared<GuidedOperator>(config_.simulation, pattern_);
      context_.scene_operator = operator_->hands();
    }
  }
  stop_button_thread();  // it reads the devices
  devices_.reset();
  auto devices = RigDevices::open(config_.devices, context_, config_.stereo);
  if (!devices) return devices.error();
  devices_ = std::move(*devices);
  start_button_thread();
  return Status::ok();
}

void Daemon::start_button_thread() {
  stop_button_ = false;
  button_thread_ = std::thread(&Daemon::button_loop, this);
}

void Daemon::stop_button_thread() {
  if (!button_thread_.joinable()) return;
  stop_button_ = true;
  button_thread_.join();
}

void Daemon::button_loop() {
  while (!stop_button_) {
    auto e = devices_->button().next_event(std::chrono::milliseconds(100));
    if (e && e->pressed) loop_->post(std::bind_front(&Daemon::on_button_press, this));
  }
}

Status Daemon::run() {
  (void)notifier_.ready(to_string(state_.load()));
  log("lscald: listening on " + config_.control.socket.string());
  if (web_) log("lscald: web console on " + web_->url());
  if (Status s = loop_->run(); !s) return s;
  (void)notifier_.stopping();
  server_->flush_all();
  if (web_) web_->flush_all();
  return Status::ok();
}

void Daemon::post(std::function<void()> task) { loop_->post(std::move(task)); }

void Daemon::request_shutdown() { loop_->post(std::bind_front(&EventLoop::stop, loop_.get())); }

void Daemon::on_signal(int signo) {
  if (signo == SIGHUP) return;  // nothing to reload: the config is read at start
  log(std::string("lscald: ") + strsignal(signo) + ", shutting down");
  loop_->stop();
}

void Daemon::on_tick() {
  const int64_t now = acquire::monotonic_now_ns();
  // Fed from the loop itself, so a stalled loop stops feeding and systemd restarts the daemon.
  int64_t interval_ns = 0;
  if (auto w = notifier_.watchdog_timeout()) interval_ns = w->count() * 1000 / 2;
  else if (config_.watchdog_ms_fallback > 0) interval_ns = config_.watchdog_ms_fallback * kMs;
  if (interval_ns > 0 && now - last_watchdog_ns_ >= interval_ns) {
    (void)notifier_.watchdog();
    last_watchdog_ns_ = now;
  }
  if (led_restore_at_ns_ != 0 && now >= led_restore_at_ns_) {
    led_restore_at_ns_ = 0;
    show(led_base_);
  }
  if (recover_at_ns_ != 0 && now >= recover_at_ns_) try_recover(now);
}

void Daemon::try_recover(int64_t now_ns) {
  recover_at_ns_ = 0;
  if (state_.load() != DaemonState::kFault) return;  // new-session reopened them already
  ++recover_attempts_;
  // On the loop thread: nothing else uses the devices in Fault. An open that blocks for long would
  // stop the watchdog feed; the backends' own timeouts are far below WatchdogSec.
  Status s = open_devices();
  if (!s) {
    recover_delay_ms_ = std::min(kRecoverMaxMs, recover_delay_ms_ * 2);
    recover_at_ns_ = now_ns + recover_delay_ms_ * kMs;
    fault_ = s.error();
    publish("recovery_failed", {{"attempt", recover_attempts_}, {"next_retry_ms", recover_delay_ms_}, {"error", error_json(s.error())}});
    return;
  }
  const nlohmann::json j = {{"attempts", recover_attempts_}, {"session", session_name_.empty() ? nlohmann::json(nullptr) : nlohmann::json(session_name_)},
                            {"poses", writer_ ? writer_->pose_ids().size() : 0}, {"was", fault_ ? error_json(*fault_) : nlohmann::json(nullptr)}};
  log("lscald: devices back after " + std::to_string(recover_attempts_) + " attempt(s)");
  fault_.reset();
  recover_attempts_ = 0;
  publish("recovered", j);
  set_state(writer_ ? DaemonState::kArmed : DaemonState::kIdle, "devices back");
}

void Daemon::on_button_press() {
  const DaemonState now = state_.load();
  if (!transition(now, Operation::kCapture).allowed)
    return publish("button_ignored", {{"state", to_string(now)}, {"reason", refused(now, Operation::kCapture).message}});
  start_capture(std::nullopt, "button");
}

void Daemon::on_request(Frontend& from, ClientId client, const Request& request) {
  const DaemonState now = state_.load();
  if (!transition(now, request.operation).allowed)
    return from.reply_error(client, request.id, kCodeRefused, refused(now, request.operation).message);
  const auto* entry = std::find_if(std::begin(kRequestHandlers), std::end(kRequestHandlers),
                                   [&](const RequestEntry& e) { return e.operation == request.operation; });
  if (entry == std::end(kRequestHandlers))
    return from.reply(client, request.id, Error(ErrorCode::kInternal, std::string("no handler for ") + to_string(request.operation)));
  if (Reply reply = (this->*entry->handler)(request, PendingReply{&from, client, request.id}))
    from.reply(client, request.id, *reply);
}

Daemon::Reply Daemon::on_status(const Request&, const PendingReply&) { return status_json(); }

Daemon::Reply Daemon::on_watch(const Request&, const PendingReply& from) {
  from.frontend->watch(from.client);
  return status_json();
}

Daemon::Reply Daemon::on_shutdown(const Request&, const PendingReply&) {
  loop_->stop();  // after this reply; run() then flushes every client
  return nlohmann::json{{"stopping", true}};
}

Daemon::Reply Daemon::on_new_session(const Request& request, const PendingReply&) {
  const std::string& name = request.session;
  auto dir = session_path(config_, name, /*must_exist=*/request.resume);
  if (!dir) return dir.error();
  std::error_code ec;
  if (!request.resume && std::filesystem::symlink_status(*dir, ec).type() != std::filesystem::file_type::not_found)
    return Error(ErrorCode::kInvalidArgument, "session '" + name + "' already exists in " + config_.session_root.string() +
                                                  " (choose another name, or resume it: new-session " + name + " --resume)");
  if (Status s = check_free_space(config_); !s) return s.error();
  if (state_.load() == DaemonState::kFault) {
    if (Status s = open_devices(); !s) {
      fault_ = s.error();
      return s.error().with_context("reopening the devices");
    }
    fault_.reset();
  }
  auto writer = request.resume ? resume_session(*dir) : create_session(*dir, config_, *devices_, pattern_);
  if (!writer) return writer.error();
  writer_ = std::move(*writer);
  session_name_ = name;
  last_pose_.reset();
  progress_.reset();
  last_result_.reset();
  last_view_.reset();
  last_scan_.reset();
  last_verification_.reset();
  last_verdict_.reset();
  verify_session_ = request.verify;
  set_state(DaemonState::kArmed, request.resume ? "resumed" : "");
  nlohmann::json j = {{"session", name}, {"directory", dir->string()}, {"poses", writer_->pose_ids().size()},
                      {"mode", verify_session_ ? "verify" : "calibrate"}};
  if (request.resume) j["resumed"] = true;
  publish("session", j);
  return j;
}

Daemon::Reply Daemon::on_capture(const Request& request, const PendingReply& from) {
  if (Status s = check_free_space(config_); !s) return s.error();
  start_capture(request.wait ? Later(from) : std::nullopt, "request");
  if (request.wait) return kReplyLater;
  return nlohmann::json{{"started", true}};
}

Daemon::Reply Daemon::on_discard_last(const Request&, const PendingReply& from) {
  auto discarded = discard_last_pose(*writer_);
  if (!discarded) return discarded.error();
  worker_->submit([this, from, pose_id = *discarded, dir = writer_->directory()] {
    return std::bind_front(&Daemon::on_discarded, this, Later(from), pose_id, session_progress(dir, config_));
  });
  return kReplyLater;
}

Daemon::Reply Daemon::on_calibrate(const Request& request, const PendingReply& from) {
  start_calibration(request.wait ? Later(from) : std::nullopt, "request");
  if (request.wait) return kReplyLater;
  return nlohmann::json{{"started", true}};
}

Daemon::Reply Daemon::on_verify(const Request& request, const PendingReply& from) {
  start_verification(request.wait ? Later(from) : std::nullopt, "request");
  if (request.wait) return kReplyLater;
  return nlohmann::json{{"started", true}};
}

Daemon::Reply Daemon::on_scan(const Request& request, const PendingReply& from) {
  if (Status s = check_free_space(config_); !s) return s.error();
  const int lines = request.lines.value_or(config_.scan.lines);
  if (lines < 2 || lines > config_.scan.max_lines)
    return Error(ErrorCode::kInvalidArgument, "scan: --lines " + std::to_string(lines) + " is outside [2, " +
                                                  std::to_string(config_.scan.max_lines) + "] (" + config_.source + ": scan.max_lines)");
  const Later reply = request.wait ? Later(from) : std::nullopt;
  ScanJob job{reply, writer_, devices_.get(), conveyor_, next_scan_id(writer_->directory()), lines};
  set_state(DaemonState::kScanning, "scan " + job.scan_id);
  const bool encoder = config_.scan.line_clock == ScanConfig::LineClock::kEncoder;
  nlohmann::json started = {{"scan", job.scan_id}, {"lines", lines}, {"line_clock", encoder ? "encoder" : "free_running"},
                            {"trigger_every", config_.scan.trigger_every}};
  if (!encoder) started["line_rate_hz"] = config_.scan.line_rate_hz;
  publish("scan_started", started);
  worker_->submit(std::bind_front(&Daemon::scan_work, this, job));
  if (request.wait) return kReplyLater;
  return nlohmann::json{{"started", true}, {"scan", job.scan_id}};
}

Daemon::Reply Daemon::on_result(const Request& request, const PendingReply&) {
  if (request.session.empty() || request.session == session_name_) {
    if (last_result_) return *last_result_;
    if (session_name_.empty()) return Error(ErrorCode::kNotFound, "no session: name one (result SESSION) or start one");
  }
  auto dir = session_path(config_, request.session.empty() ? session_name_ : request.session, /*must_exist=*/true);
  if (!dir) return dir.error();
  return load_result_summary(*dir);
}

Daemon::Reply Daemon::on_replay(const Request& request, const PendingReply& from) {
  auto source = session_path(config_, request.session, /*must_exist=*/true);
  if (!source) return source.error();
  auto name = replay_session_name(config_, request.session);
  if (!name) return name.error();
  const DaemonState back_to = state_.load();
  set_state(DaemonState::kCalibrating, "replay " + request.session);
  const Later reply = request.wait ? Later(from) : std::nullopt;
  worker_->submit([this, reply, back_to, source = *source, target = config_.session_root / *name] {
    return std::bind_front(&Daemon::on_replayed, this, reply, back_to, replay_session(source, target, config_));
  });
  if (request.wait) return kReplyLater;
  return nlohmann::json{{"started", true}, {"session", *name}};
}

Daemon::Reply Daemon::on_view(const Request&, const PendingReply&) {
  if (!last_view_) return Error(ErrorCode::kNotFound, session_name_.empty() ? "no session: start one (new-session NAME) and capture"
                                                                            : "no pose captured yet in session '" + session_name_ + "'");
  return *last_view_;
}

Daemon::Reply Daemon::on_web_token(const Request&, const PendingReply&) {
  if (!web_) return Error(ErrorCode::kNotFound, "the web console is off (" + config_.source + ": web.enabled is false)");
  return nlohmann::json{{"token", web_->token()}, {"url", web_->url()}, {"token_file", config_.web.token_file.string()}};
}

Expected<std::string> Daemon::report_html(const std::string& session) const {
  auto dir = session_path(config_, session, /*must_exist=*/true);
  if (!dir) return dir.error();
  const auto file = *dir / "report.html";
  std::error_code ec;
  if (std::filesystem::symlink_status(file, ec).type() != std::filesystem::file_type::regular)
    return Error(ErrorCode::kNotFound, "session '" + session + "' has no report yet (calibrate it)");
  return read_file(file);
}

void Daemon::start_capture(Later reply, const char* origin) {
  set_state(DaemonState::kCapturing, origin);
  CaptureJob job{std::move(reply), writer_, devices_.get(), operator_, "p" + std::to_string(writer_->pose_ids().size() + 1)};
  worker_->submit(std::bind_front(&Daemon::capture_work, this, std::move(job)));
}

EventLoop::Task Daemon::capture_work(const CaptureJob& job) {
  const auto failed = [&](CaptureStep step, const Error& e) -> EventLoop::Task {
    return std::bind_front(&Daemon::on_capture_failed, this, job.reply, job.pose_id, step, e);
  };
  auto pair = job.devices->capture();
  if (!pair) return failed(CaptureStep::kPair, pair.error());
  if (Status s = store_pose(*job.writer, *job.devices, job.pose_id, *pair); !s) return failed(CaptureStep::kStore, s.error());
  loop_->post(std::bind_front(&Daemon::set_state, this, DaemonState::kMeasuring, std::string()));
  auto measured = measure_new_pose(job.writer->directory(), job.pose_id, config_, pair->frame.image);
  if (!measured) return failed(CaptureStep::kMeasure, measured.error());
  // The simulated operator moves on to the pose the guidance advises (or the next listed one).
  std::optional<OperatorMove> moved;
  if (job.scene_operator) moved = job.scene_operator->move_on(measured->progress ? &*measured->progress : nullptr);
  return std::bind_front(&Daemon::on_pose, this, job.reply, std::move(*measured), std::move(moved));
}

void Daemon::on_pose(const Later& reply, const MeasuredPose& pose, const std::optional<OperatorMove>& moved) {
  last_pose_ = pose.quality;
  last_view_ = pose.view;
  if (pose.progress) progress_ = *pose.progress;
  if (moved) last_move_ = *moved;
  nlohmann::json j = {{"quality", pose.quality.to_json()}};
  if (pose.progress) j["progress"] = pose.progress->to_json();
  if (moved) j["operator"] = moved->to_json();
  publish("pose", j);
  reply_later(reply, j);
  const bool accepted = pose.quality.accepted;
  show(accepted ? acquire::LedPattern::kOn : acquire::LedPattern::kError, accepted ? 0 : kErrorHoldMs);
  set_state(DaemonState::kArmed, accepted ? "pose accepted" : "pose rejected");
  if (verify_session_) {
    // A verify session: every accepted pose (button or request) is tested with those before it.
    if (accepted) start_verification(std::nullopt, "auto");
    return;
  }
  if (config_.auto_calibrate && pose.progress && pose.progress->enough) start_calibration(std::nullopt, "auto");
}

void Daemon::on_capture_failed(const Later& reply, const std::string& pose_id, CaptureStep step, const Error& error) {
  const bool device_lost = step == CaptureStep::kPair && error.code == ErrorCode::kUnavailable;
  const bool session_full = step == CaptureStep::kStore && error.code == ErrorCode::kNoSpace;
  if (step == CaptureStep::kMeasure || (step == CaptureStep::kStore && !session_full)) {
    // The session on disk cannot be trusted any more: Fault until new-session.
    reply_later(reply, error);
    return enter_fault(step == CaptureStep::kStore ? error.with_context("storing the pose") : error);
  }
  // add_pose left nothing of the pose behind when the disk was full: the session is intact, and
  // capturing works again once there is space. Not a fault; nor is a missed or failed pair.
  const Error e = !session_full ? error
                                : Error(error.code, "pose " + pose_id + " not stored: the session root " + config_.session_root.string() +
                                                        " is full (" + error.message + "); the session is intact: free space and capture again");
  publish("capture_failed", error_json(e));
  reply_later(reply, e);
  if (device_lost) return enter_fault(e, /*device=*/true);
  show(acquire::LedPattern::kError, kErrorHoldMs);
  set_state(DaemonState::kArmed, session_full ? "session root full" : "capture failed");
}

void Daemon::on_discarded(const Later& reply, const std::string& pose_id, const Expected<SessionProgress>& progress) {
  nlohmann::json j = {{"discarded", pose_id}};
  if (progress) {
    progress_ = *progress;
    j["progress"] = progress->to_json();
  }
  publish("discarded", j);
  reply_later(reply, j);
}

EventLoop::Task Daemon::scan_work(const ScanJob& job) {
  auto recorded = record_session_scan(*job.writer, *job.devices, job.conveyor.get(), job.scan_id, job.lines, config_.scan);
  if (const auto* failed = std::get_if<ScanFailure>(&recorded))
    return std::bind_front(&Daemon::on_scan_failed, this, job.reply, job.scan_id, failed->error, failed->devices_lost);
  loop_->post(std::bind_front(&Daemon::set_state, this, DaemonState::kMeasuring, std::string("checking scan ") + job.scan_id));
  auto& scan = std::get<RecordedScan>(recorded);
  ScanOutcome out{job.scan_id, scan.directory, std::move(scan.record), check_scan(job.writer->directory(), job.scan_id, config_)};
  add_receive_guidance(out.record, out.motion);
  return std::bind_front(&Daemon::on_scanned, this, job.reply, std::move(out));
}

void Daemon::on_scan_failed(const Later& reply, const std::string& scan_id, const Error& error, bool device) {
  const Error e = error.code == ErrorCode::kNoSpace
                      ? Error(error.code, "scan " + scan_id + " not recorded: the session root " + config_.session_root.string() +
                                              " is full (" + error.message + "); free space and scan again")
                      : error;
  publish("scan_failed", {{"scan", scan_id}, {"error", error_json(e)}});
  reply_later(reply, e);
  if (device) return enter_fault(e, /*device=*/true);
  show(acquire::LedPattern::kError, kErrorHoldMs);
  set_state(DaemonState::kArmed, "scan failed");
}

void Daemon::on_scanned(const Later& reply, const ScanOutcome& outcome) {
  last_scan_ = outcome.to_json();
  log("lscald: " + (*last_scan_)["summary"].get<std::string>() + (outcome.motion.usable ? "; usable" : "; not usable"));
  publish("scan", *last_scan_);
  reply_later(reply, *last_scan_);
  const bool complete = outcome.record.status == "complete";
  const bool good = complete && outcome.motion.usable;
  if (!good) show(acquire::LedPattern::kError, kErrorHoldMs);
  set_state(DaemonState::kArmed, "scan " + outcome.scan_id + (good ? " usable" : complete ? " not usable" : " ended: " + outcome.record.status));
}

void Daemon::start_calibration(Later reply, const char* origin) {
  set_state(DaemonState::kCalibrating, origin);
  worker_->submit([this, reply, dir = writer_->directory()] {
    return std::bind_front(&Daemon::on_calibrated, this, reply, calibrate_session(dir, config_, /*update_rig=*/true));
  });
}

void Daemon::on_calibrated(const Later& reply, const Expected<CalibrationOutcome>& outcome) {
  if (!outcome) {
    publish("calibration_failed", error_json(outcome.error()));
    reply_later(reply, outcome.error());
    show(acquire::LedPattern::kError, kErrorHoldMs);
    return set_state(DaemonState::kArmed, "calibration failed");
  }
  last_result_ = outcome->to_json();
  publish("result", *last_result_);
  reply_later(reply, *last_result_);
  if (!outcome->result.quality_passed) show(acquire::LedPattern::kError, kErrorHoldMs);
  set_state(DaemonState::kArmed, outcome->result.quality_passed ? "calibrated" : "calibration failed its quality checks");
}

void Daemon::start_verification(Later reply, const char* origin) {
  set_state(DaemonState::kCalibrating, std::string("verifying (") + origin + ")");
  worker_->submit([this, reply, dir = writer_->directory()] {
    return std::bind_front(&Daemon::on_verified, this, reply, verify_session(dir, config_));
  });
}

void Daemon::on_verified(const Later& reply, const Expected<VerificationOutcome>& outcome) {
  if (!outcome) {
    publish("verification_failed", error_json(outcome.error()));
    reply_later(reply, outcome.error());
    show(acquire::LedPattern::kError, kErrorHoldMs);
    return set_state(DaemonState::kArmed, "verification failed");
  }
  last_verification_ = outcome->to_json();
  last_verdict_ = outcome->record.result.verdict;
  publish("verification", *last_verification_);
  reply_later(reply, *last_verification_);
  set_state(DaemonState::kArmed, std::string("verdict ") + to_string(*last_verdict_));
}

void Daemon::on_replayed(const Later& reply, DaemonState back_to, const Expected<nlohmann::json>& result) {
  if (result) publish("result", *result);
  else publish("replay_failed", error_json(result.error()));
  reply_later(reply, result);
  set_state(back_to, result ? "replayed" : "replay failed");
}

void Daemon::reply_later(const Later& reply, const Expected<nlohmann::json>& result) {
  if (reply) reply->frontend->reply(reply->client, reply->id, result);
}

void Daemon::publish(const std::string& event, const nlohmann::json& data) {
  server_->publish(event, data);
  if (web_) web_->publish(event, data);
}

void Daemon::set_state(DaemonState state, const std::string& detail) {
  const DaemonState before = state_.exchange(state);
  std::string status = to_string(state);
  if (!session_name_.empty()) status += " session=" + session_name_;
  if (progress_) status += " poses=" + std::to_string(progress_->accepted) + "/" + std::to_string(progress_->poses);
  if (!detail.empty()) status += " " + detail;
  (void)notifier_.status(status);
  if (before != state) publish("state", {{"state", to_string(state)}, {"from", to_string(before)}, {"detail", detail}});
  switch (state) {
    case DaemonState::kIdle: led_base_ = acquire::LedPattern::kOff; break;
    case DaemonState::kArmed:
      led_base_ = progress_ && progress_->enough ? acquire::LedPattern::kBlinkSlow : acquire::LedPattern::kOn;
      // After a verification the LED holds its verdict until the next one or a new session:
      // steady on = pass, the error pattern = recalibrate, slow blink = cannot test (more poses).
      if (last_verdict_)
        led_base_ = *last_verdict_ == Verdict::kPass          ? acquire::LedPattern::kOn
                    : *last_verdict_ == Verdict::kRecalibrate ? acquire::LedPattern::kError
                                                              : acquire::LedPattern::kBlinkSlow;
      break;
    case DaemonState::kCapturing:
    case DaemonState::kMeasuring:
    case DaemonState::kCalibrating: led_base_ = acquire::LedPattern::kBlinkFast; break;
    case DaemonState::kFault: led_base_ = acquire::LedPattern::kError; break;
    case DaemonState::kScanning: led_base_ = acquire::LedPattern::kScanning; break;
  }
  if (led_restore_at_ns_ == 0) show(led_base_);
}

void Daemon::show(acquire::LedPattern pattern, int hold_ms) {
  if (!devices_) return;
  if (hold_ms > 0) led_restore_at_ns_ = acquire::monotonic_now_ns() + hold_ms * kMs;
  // A failing LED must not stop the rig; its error shows in status (led health).
  (void)devices_->led().set_pattern(pattern);
}

void Daemon::enter_fault(const Error& error, bool device) {
  fault_ = error;
  log("lscald: fault: " + error.message);
  nlohmann::json j = error_json(error);
  if (device) {
    recover_delay_ms_ = kRecoverFirstMs;
    recover_attempts_ = 0;
    recover_at_ns_ = acquire::monotonic_now_ns() + recover_delay_ms_ * kMs;
    j["recovery"] = "reopening the devices every " + std::to_string(kRecoverFirstMs) + ".." + std::to_string(kRecoverMaxMs) +
                    " ms; the session and its poses are kept";
  }
  publish("fault", j);
  set_state(DaemonState::kFault, error.message);
}

nlohmann::json Daemon::status_json() const {
  nlohmann::json j = {{"state", to_string(state_.load())},
                      {"session", session_name_.empty() ? nlohmann::json(nullptr) : nlohmann::json(session_name_)},
                      {"session_root", config_.session_root.string()},
                      {"simulated", truth_.has_value()}};
  if (writer_) j["session_dir"] = writer_->directory().string();
  if (web_) j["web"] = {{"url", web_->url()}};
  if (fault_) j["fault"] = error_json(*fault_);
  if (recover_at_ns_ != 0)
    j["recovery"] = {{"attempts", recover_attempts_},
                     {"next_retry_ms", std::max<int64_t>(0, (recover_at_ns_ - acquire::monotonic_now_ns()) / kMs)}};
  if (last_pose_) j["last_pose"] = last_pose_->to_json();
  if (progress_) j["progress"] = progress_->to_json();
  if (last_result_) j["result"] = *last_result_;
  if (writer_) j["mode"] = verify_session_ ? "verify" : "calibrate";
  if (last_verification_) j["verification"] = *last_verification_;
  if (last_scan_) j["last_scan"] = *last_scan_;
  if (devices_) {
    j["devices"] = {{"line_camera", devices_->line_camera_name()}, {"frame_camera", devices_->frame_camera_name()}};
    j["led"] = acquire::to_string(devices_->led().pattern());
  }
  if (truth_) {
    const auto& in = truth_->line_camera.intrinsics;
    j["truth"] = {{"f_px", in.f}, {"v0_px", in.v0}, {"k", in.k}, {"distortion_model", to_string(in.distortion)}};
    if (conveyor_truth_) j["truth"]["conveyor"] = *conveyor_truth_;
    if (operator_) {
      j["operator"] = {{"mode", config_.simulation.guided ? "guided" : "list"},
                       {"pose_index", operator_->hands()->pose_index()},
                       {"poses", operator_->hands()->pose_count()},
                       {"holding", (last_move_ ? *last_move_ : operator_->first_move()).to_json()}};
    }
  }
  return j;
}

}  // namespace lscal::daemon

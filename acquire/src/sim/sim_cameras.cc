#include "sim/sim_cameras.h"

#include <algorithm>
#include <sstream>

namespace lscal::acquire::sim {

namespace {

Expected<std::set<uint64_t>> parse_list(const Settings& s, const std::string& key) {
  std::set<uint64_t> out;
  std::stringstream in(s.string_or(key, ""));
  std::string item;
  while (std::getline(in, item, ',')) {
    item.erase(0, item.find_first_not_of(' '));
    if (item.empty()) continue;
    Settings one(s.context(), {{key, item}});
    auto v = one.integer_or(key, 0, 1, INT64_MAX);
    if (!v) return v.error();
    out.insert(static_cast<uint64_t>(*v));
  }
  return out;
}

// Brings a produced image to the configured size and depth; an image of another size is a
// size-mismatch buffer, as a camera would report it.
Capture conform(Expected<cv::Mat> produced, int rows, int cols, int depth) {
  Capture c;
  if (!produced) {
    c.status = CaptureStatus::kFailed;
    c.detail = produced.error().message;
    return c;
  }
  cv::Mat img = std::move(*produced);
  if (img.rows != rows || img.cols != cols || img.channels() != 1) {
    c.status = CaptureStatus::kSizeMismatch;
    c.detail = "produced " + std::to_string(img.cols) + "x" + std::to_string(img.rows) + "x" +
               std::to_string(img.channels()) + ", configured " + std::to_string(cols) + "x" + std::to_string(rows);
    return c;
  }
  if (img.depth() != depth) {
    const double scale = depth == CV_16U ? 257.0 : 1.0 / 257.0;
    img.convertTo(img, depth, scale);
  }
  c.image = img.isContinuous() ? img : img.clone();
  return c;
}

}  // namespace

Expected<FaultPlan> FaultPlan::from_settings(const Settings& s) {
  FaultPlan p;
  auto latency = s.number_or("latency_ms", 2.0, 0.0, 60000.0);
  if (!latency) return latency.error();
  p.latency = std::chrono::microseconds(static_cast<int64_t>(*latency * 1000.0));
  auto late = s.number_or("late_ms", 300.0, 0.0, 60000.0);
  if (!late) return late.error();
  p.late_by = std::chrono::microseconds(static_cast<int64_t>(*late * 1000.0));
  for (auto [key, set] : {std::pair{"drop_triggers", &p.drop}, std::pair{"late_triggers", &p.late},
                          std::pair{"fail_triggers", &p.fail}}) {
    auto v = parse_list(s, key);
    if (!v) return v.error();
    *set = std::move(*v);
  }
  return p;
}

// --- TriggerScheduler ------------------------------------------------------------------------

TriggerScheduler::TriggerScheduler(FaultPlan plan, ImageProducer produce, Completion complete)
    : plan_(std::move(plan)), produce_(std::move(produce)), complete_(std::move(complete)) {}

TriggerScheduler::~TriggerScheduler() { stop(); }

void TriggerScheduler::start() {
  std::lock_guard lock(mutex_);
  if (running_) return;
  running_ = true;
  triggers_ = 0;
  jobs_.clear();
  thread_ = std::thread([this] { loop(); });
}

void TriggerScheduler::stop() {
  {
    std::lock_guard lock(mutex_);
    if (!running_) return;
    running_ = false;
  }
  wake_.notify_all();
  thread_.join();
  jobs_.clear();
}

uint64_t TriggerScheduler::trigger(int64_t trigger_time_ns) {
  std::lock_guard lock(mutex_);
  const uint64_t seq = ++triggers_;
  if (!running_ || plan_.drop.count(seq) != 0) return seq;
  int64_t due = trigger_time_ns + std::chrono::duration_cast<std::chrono::nanoseconds>(plan_.latency).count();
  if (plan_.late.count(seq) != 0) due += std::chrono::duration_cast<std::chrono::nanoseconds>(plan_.late_by).count();
  jobs_.push_back({due, seq, trigger_time_ns});
  wake_.notify_all();
  return seq;
}

bool TriggerScheduler::overdue(int64_t now_ns) const {
  std::lock_guard lock(mutex_);
  return running_ && (producing_ || std::any_of(jobs_.begin(), jobs_.end(), [&](const Job& j) { return j.due_ns <= now_ns; }));
}

void TriggerScheduler::loop() {
  std::unique_lock lock(mutex_);
  while (running_) {
    if (jobs_.empty()) {
      wake_.wait(lock);
      continue;
    }
    auto next = std::min_element(jobs_.begin(), jobs_.end(), [](const Job& a, const Job& b) { return a.due_ns < b.due_ns; });
    const int64_t now = monotonic_now_ns();
    if (next->due_ns > now) {
      wake_.wait_for(lock, std::chrono::nanoseconds(next->due_ns - now));
      continue;
    }
    const Job job = *next;
    jobs_.erase(next);
    const bool fail = plan_.fail.count(job.trigger_sequence) != 0;
    producing_ = true;
    lock.unlock();
    // Rendering and delivery run unlocked, so triggers can be queued meanwhile; stop() waits
    // for this iteration through join().
    Capture c;
    if (fail) {
      c.status = CaptureStatus::kMissingPackets;
      c.detail = "simulated packet loss (fail_triggers)";
    } else {
      // The producer's failures surface as failed buffers.
      Expected<cv::Mat> img = produce_(job.trigger_sequence, job.trigger_time_ns);
      if (img) c.image = std::move(*img);
      else {
        c.status = CaptureStatus::kFailed;
        c.detail = img.error().message;
      }
    }
    c.sequence = job.trigger_sequence;  // the camera numbers frames at exposure
    c.trigger_sequence = job.trigger_sequence;
    c.device_timestamp_ns = job.trigger_time_ns;
    c.host_timestamp_ns = monotonic_now_ns();
    complete_(std::move(c));
    lock.lock();
    producing_ = false;
  }
}

// --- helpers ---------------------------------------------------------------------------------

PeriodicTimer::PeriodicTimer(std::chrono::nanoseconds period, std::function<void(int64_t)> tick) {
  next_ns_ = monotonic_now_ns();
  thread_ = std::thread([this, period, tick = std::move(tick)] {
    // steady_clock is the clock of monotonic_now_ns().
    auto next = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(next_ns_));
    std::unique_lock lock(mutex_);
    while (!stop_) {
      const int64_t scheduled = next_ns_;
      lock.unlock();
      tick(scheduled);
      lock.lock();
      next += period;
      next_ns_ = scheduled + period.count();
      wake_.wait_until(lock, next, [this] { return stop_; });
    }
  });
}

int64_t PeriodicTimer::next_due_ns() const {
  std::lock_guard lock(mutex_);
  return next_ns_;
}

PeriodicTimer::~PeriodicTimer() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

RisingEdgeSubscription::RisingEdgeSubscription(std::shared_ptr<InMemoryGpioLine> line,
                                               std::function<void(int64_t)> on_rising)
    : line_(std::move(line)) {
  id_ = line_->add_listener([on_rising = std::move(on_rising)](const GpioEdge& e) {
    if (e.level) on_rising(e.timestamp_ns);
  });
}

RisingEdgeSubscription::~RisingEdgeSubscription() { line_->remove_listener(id_); }

Status SimTriggerInput::check_wiring(Mode mode, const std::string& setting) const {
  if (mode == Mode::kLine && !wiring_.gpio) {
    return Error(ErrorCode::kInvalidArgument, "setting '" + setting +
                                                  "': a hardware trigger needs the rig's in-memory GPIO "
                                                  "(BackendContext::gpio) to wire the trigger line");
  }
  return Status::ok();
}

Status SimTriggerInput::start(Mode mode, std::chrono::nanoseconds free_period, ImageProducer produce,
                              Completion complete) {
  {
    std::lock_guard lock(scheduler_mutex_);
    scheduler_ = std::make_unique<TriggerScheduler>(plan_, std::move(produce), std::move(complete));
  }
  scheduler_->start();
  if (mode == Mode::kLine) {
    edges_ = std::make_unique<RisingEdgeSubscription>(wiring_.gpio->line(wiring_.trigger_line),
                                                      [this](int64_t t) { scheduler_->trigger(t); });
  } else if (mode == Mode::kFree) {
    std::lock_guard lock(scheduler_mutex_);
    timer_ = std::make_unique<PeriodicTimer>(free_period, [this](int64_t scheduled) { scheduler_->trigger(scheduled); });
  }
  return Status::ok();
}

void SimTriggerInput::stop() {
  // Sources first, so nothing triggers a stopped scheduler.
  edges_.reset();
  {
    // The timer's thread takes no lock of ours: joining it under scheduler_mutex_ is safe.
    std::lock_guard lock(scheduler_mutex_);
    timer_.reset();
  }
  if (scheduler_) scheduler_->stop();
  std::lock_guard lock(scheduler_mutex_);
  scheduler_.reset();
}

bool SimTriggerInput::overdue() const {
  std::lock_guard lock(scheduler_mutex_);
  const int64_t now = monotonic_now_ns();
  // Free running, a frame is owed whenever the timer's next tick is due (its thread is late).
  return (scheduler_ && scheduler_->overdue(now)) || (timer_ && timer_->next_due_ns() <= now);
}

void SimTriggerInput::software_trigger() {
  if (scheduler_) scheduler_->trigger(monotonic_now_ns());
}

uint64_t SimTriggerInput::trigger_at(int64_t time_ns) {
  std::lock_guard lock(scheduler_mutex_);
  return scheduler_ ? scheduler_->trigger(time_ns) : 0;
}

namespace {
SimTriggerInput::Mode mode_of(TriggerSource s) {
  switch (s) {
    case TriggerSource::kFreeRunning: return SimTriggerInput::Mode::kFree;
    case TriggerSource::kSoftware: return SimTriggerInput::Mode::kSoftware;
    default: return SimTriggerInput::Mode::kLine;
  }
}
std::chrono::nanoseconds period_of(double rate_hz) {
  return std::chrono::nanoseconds(static_cast<int64_t>(1e9 / rate_hz));
}
}  // namespace

// --- SimLineScanCamera -----------------------------------------------------------------------

SimLineScanCamera::SimLineScanCamera(std::string name, FaultPlan plan, LineProducer produce, SimWiring wiring,
                                     Restamp restamp, std::optional<RecordedLines> recorded)
    : LineScanCameraDevice(std::move(name)),
      produce_(std::move(produce)),
      restamp_(std::move(restamp)),
      recorded_(std::move(recorded)),
      input_(std::move(plan), std::move(wiring)) {}

SimLineScanCamera::~SimLineScanCamera() { (void)close(); }

Status SimLineScanCamera::do_configure(const LineScanConfig& config) {
  if (recorded_ && recorded_->check)
    if (Status s = recorded_->check(config); !s) return s;
  // A recorded scan's LineStart needs no trigger line: the recorded times stand in for the edges.
  const bool paced = recorded_ && recorded_->capture_offset_ns && config.encoder_triggered();
  Status wired = paced ? Status::ok() : input_.check_wiring(mode_of(config.trigger), "trigger");
  if (!wired) return wired;
  config_ = config;
  return Status::ok();
}

Status SimLineScanCamera::do_start() {
  const LineScanConfig c = config_;
  const bool line_start = c.encoder_triggered();
  {
    std::lock_guard lock(lines_mutex_);
    edges_ = captures_ = 0;
    pending_lines_.clear();
    captured_lines_.clear();
  }
  const int64_t line_period_ns = static_cast<int64_t>(1e9 / (c.frame_rate_hz * c.lines_per_capture));
  Status started = input_.start(
      line_start ? SimTriggerInput::Mode::kSoftware : mode_of(c.trigger), period_of(c.frame_rate_hz),
      [this, c, line_start, line_period_ns](uint64_t seq, int64_t trigger_ns) -> Expected<cv::Mat> {
        std::vector<int64_t> times;
        if (line_start) {
          std::lock_guard lock(lines_mutex_);
          auto it = captured_lines_.find(seq);
          if (it == captured_lines_.end()) return Error(ErrorCode::kInternal, "no line times for capture " + std::to_string(seq));
          times = std::move(it->second);
          captured_lines_.erase(it);
        } else {
          // The timer's tick is the capture's last line, as a LineStart capture's trigger is its last
          // edge: the buffer completes `latency` after its last line's exposure, as a camera's does.
          for (int i = 0; i < c.lines_per_capture; ++i) times.push_back(trigger_ns - (c.lines_per_capture - 1 - i) * line_period_ns);
        }
        return produce_(seq, times);
      },
      [this, c](Capture raw) {
        if (restamp_) restamp_(raw);
        if (!raw.ok()) return deliver(std::move(raw));
        Capture conformed = conform(std::move(raw.image), c.lines_per_capture, c.width,
                                    c.pixel_format == LinePixelFormat::kMono8 ? CV_8U : CV_16U);
        raw.status = conformed.status;
        raw.detail = conformed.detail;
        raw.image = conformed.image;
        deliver(std::move(raw));
      });
  if (!started || !line_start) return started;
  if (recorded_ && recorded_->capture_offset_ns) {
    {
      std::lock_guard lock(pacer_mutex_);
      pacer_stop_ = false;
    }
    pacer_ = std::thread([this] { replay_edges(); });
    return Status::ok();
  }
  line_edges_ = std::make_unique<RisingEdgeSubscription>(input_.wiring().gpio->line(input_.wiring().line_start_line()),
                                                         [this](int64_t t) { line_edge(t); });
  return Status::ok();
}

void SimLineScanCamera::line_edge(int64_t time_ns) {
  uint64_t seq = 0;
  int64_t last = 0;
  {
    std::lock_guard lock(lines_mutex_);
    const uint64_t edge = edges_++;
    if (edge % static_cast<uint64_t>(config_.encoder_divider) != 0) return;
    pending_lines_.push_back(time_ns);
    if (static_cast<int>(pending_lines_.size()) < config_.lines_per_capture) return;
    seq = ++captures_;  // the scheduler numbers triggers in the same order: only this thread triggers it
    last = pending_lines_.back();
    captured_lines_[seq] = std::move(pending_lines_);
    pending_lines_.clear();
  }
  // The capture completes after its last line; the scheduler's fault plan applies per capture.
  if (input_.trigger_at(last) == 0) {
    std::lock_guard lock(lines_mutex_);
    captured_lines_.erase(seq);
  }
}

// The encoder of a recorded scan: capture k's lines at the recorded pace, from the previous
// capture's time to its own (encoder_divider edges per line, as line_edge() counts them), the
// last of them at the start + capture_offset_ns(k). It stops after the recording's last capture.
void SimLineScanCamera::replay_edges() {
  const int lines = config_.lines_per_capture, divider = config_.encoder_divider;
  const int64_t start_ns = monotonic_now_ns();
  std::optional<int64_t> previous;
  for (uint64_t k = 1;; ++k) {
    const std::optional<int64_t> offset = recorded_->capture_offset_ns(k);
    if (!offset) return;
    if (!previous) {  // before the first capture: as long as the second took
      const std::optional<int64_t> second = recorded_->capture_offset_ns(2);
      previous = *offset - (second ? *second - *offset : 0);
    }
    const int64_t due_ns = start_ns + *offset;
    {
      std::unique_lock lock(pacer_mutex_);
      const auto due = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(due_ns));
      if (pacer_wake_.wait_until(lock, due, [this] { return pacer_stop_; })) return;
    }
    for (int i = 1; i <= lines; ++i) {
      const int64_t t = start_ns + *previous + (*offset - *previous) * i / lines;
      for (int e = 0; e < divider; ++e) line_edge(t);
    }
    previous = offset;
  }
}

Status SimLineScanCamera::do_stop() {
  {
    std::lock_guard lock(pacer_mutex_);
    pacer_stop_ = true;
  }
  pacer_wake_.notify_all();
  if (pacer_.joinable()) pacer_.join();
  line_edges_.reset();  // no more lines before the scheduler stops
  input_.stop();
  return Status::ok();
}

Status SimLineScanCamera::do_software_trigger() {
  input_.software_trigger();
  return Status::ok();
}

// --- SimFrameCamera --------------------------------------------------------------------------

SimFrameCamera::SimFrameCamera(std::string name, FaultPlan plan, FrameProducer produce, SimWiring wiring,
                               Restamp restamp, StreamedProducer streamed)
    : FrameCameraDevice(std::move(name)),
      produce_(std::move(produce)),
      restamp_(std::move(restamp)),
      streamed_(std::move(streamed)),
      input_(std::move(plan), std::move(wiring)) {}

SimFrameCamera::~SimFrameCamera() { (void)close(); }

Expected<FrameCameraConfig> SimFrameCamera::do_configure(const FrameCameraConfig& config) {
  Status wired = input_.check_wiring(config.external_trigger ? SimTriggerInput::Mode::kLine
                                                             : SimTriggerInput::Mode::kFree,
                                     "external_trigger");
  if (!wired) return wired.error();
  config_ = config;
  return config;
}

Status SimFrameCamera::do_start() {
  const FrameCameraConfig c = config_;
  return input_.start(
      c.external_trigger ? SimTriggerInput::Mode::kLine : SimTriggerInput::Mode::kFree, period_of(c.frame_rate_hz),
      [this, c](uint64_t seq, int64_t exposure_ns) {
        if (!c.external_trigger && streamed_)
          if (auto frame = streamed_(exposure_ns)) return std::move(*frame);
        return produce_(seq);
      },
      [this, c](Capture raw) {
        if (!c.external_trigger) raw.trigger_sequence.reset();  // free running: no trigger
        if (!raw.ok()) return deliver(std::move(raw));
        Capture conformed = conform(std::move(raw.image), c.height, c.width,
                                    c.pixel_format == FramePixelFormat::kY16 ? CV_16U : CV_8U);
        raw.status = conformed.status;
        raw.detail = conformed.detail;
        raw.image = conformed.image;
        // Frame timestamps are exposure times (as V4L2 reports them), not delivery times.
        raw.host_timestamp_ns = raw.device_timestamp_ns;
        if (restamp_) restamp_(raw);
        deliver(std::move(raw));
      });
}

Status SimFrameCamera::do_stop() {
  input_.stop();
  return Status::ok();
}

}  // namespace lscal::acquire::sim

#include "gpiod/gpiod_devices.h"

#include <gpiod.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <thread>
#include <utility>

#include "errno_text.h"
#include "lscal/acquire/capture.h"
#include "lscal/acquire/gpio_line.h"

namespace lscal::acquire {

namespace {

constexpr const char* kConsumer = "lscal";

// An opened (not yet requested) line and the chip that owns it; closes the chip on destruction.
class GpiodLine {
 public:
  static Expected<std::unique_ptr<GpiodLine>> open(const GpioLineSpec& spec, const std::string& device) {
    auto l = std::unique_ptr<GpiodLine>(new GpiodLine());
    if (!spec.name.empty()) {
      errno = 0;
      l->line_ = gpiod_line_find(spec.name.c_str());
      if (l->line_ == nullptr) {
        return Error(errno == 0 ? ErrorCode::kNotFound : ErrorCode::kUnavailable,
                     device + ": setting 'line': no GPIO line named \"" + spec.name + "\" on any chip" +
                         (errno == 0 ? "" : " (" + errno_text() + ")") + " (gpioinfo lists the line names)");
      }
      l->chip_ = gpiod_line_get_chip(l->line_);
      return l;
    }
    l->chip_ = gpiod_chip_open_lookup(spec.chip.c_str());
    if (l->chip_ == nullptr) {
      return Error(ErrorCode::kUnavailable, device + ": setting 'chip': cannot open GPIO chip '" + spec.chip +
                                                "': " + errno_text() + " (gpiodetect lists the chips)");
    }
    const unsigned n = gpiod_chip_num_lines(l->chip_);
    if (*spec.offset < 0 || static_cast<unsigned>(*spec.offset) >= n) {
      return Error(ErrorCode::kInvalidArgument, device + ": setting 'offset': line " + std::to_string(*spec.offset) +
                                                    " is out of range: " + spec.chip + " has " + std::to_string(n) +
                                                    " lines (0.." + std::to_string(n == 0 ? 0 : n - 1) + ")");
    }
    l->line_ = gpiod_chip_get_line(l->chip_, static_cast<unsigned>(*spec.offset));
    if (l->line_ == nullptr) {
      return Error(ErrorCode::kUnavailable, device + ": cannot get line " + spec.describe() + ": " + errno_text());
    }
    return l;
  }
  ~GpiodLine() {
    if (line_ != nullptr) gpiod_line_release(line_);
    if (chip_ != nullptr) gpiod_chip_close(chip_);
  }
  gpiod_line* get() const { return line_; }

 private:
  GpiodLine() = default;
  gpiod_chip* chip_ = nullptr;
  gpiod_line* line_ = nullptr;
};

// An output kind (TriggerOutput, StatusLed) on a line requested as output on open and released
// on close; the level is the logical one, inverted here for active-low wiring.
template <typename Kind>
class GpiodOutput final : public Kind {
 public:
  template <typename... KindArgs>
  explicit GpiodOutput(GpioLineSpec spec, KindArgs&&... kind_args)
      : Kind(std::forward<KindArgs>(kind_args)...), spec_(std::move(spec)) {}
  ~GpiodOutput() override { (void)this->close(); }

 protected:
  Status do_open() override {
    auto l = GpiodLine::open(spec_, this->name());
    if (!l) return l.error();
    if (gpiod_line_request_output((*l)->get(), kConsumer, spec_.active_low ? 1 : 0) != 0) {
      return Error(ErrorCode::kUnavailable, "cannot request line " + spec_.describe() + " as output: " +
                                                errno_text() + " (is another program using it?)");
    }
    line_ = std::move(*l);
    return Status::ok();
  }
  Status do_set_active(bool active) override {
    if (gpiod_line_set_value(line_->get(), active != spec_.active_low ? 1 : 0) != 0)
      return Error(ErrorCode::kUnavailable, std::string("cannot set the line: ") + errno_text());
    return Status::ok();
  }
  Status do_close() override {
    line_.reset();
    return Status::ok();
  }

 private:
  const GpioLineSpec spec_;
  std::unique_ptr<GpiodLine> line_;
};

// Both-edge events read on a thread; the kernel's event timestamps (CLOCK_MONOTONIC on the
// v1 uAPI since Linux 5.7) go to the debouncer.
class GpiodButtonInput final : public ButtonInput {
 public:
  GpiodButtonInput(std::string name, std::chrono::microseconds debounce, GpioLineSpec spec)
      : ButtonInput(std::move(name), debounce), spec_(std::move(spec)) {}
  ~GpiodButtonInput() override { (void)close(); }

 protected:
  Status do_open() override {
    auto l = GpiodLine::open(spec_, name());
    if (!l) return l.error();
    if (gpiod_line_request_both_edges_events((*l)->get(), kConsumer) != 0) {
      return Error(ErrorCode::kUnavailable, "cannot request edge events on line " + spec_.describe() + ": " +
                                                errno_text() + " (is another program using it?)");
    }
    // Read before the reader thread shares the line; edges from here on are queued by the kernel.
    const int value = gpiod_line_get_value((*l)->get());
    if (value < 0) return Error(ErrorCode::kUnavailable, "cannot read line " + spec_.describe() + ": " + errno_text());
    level_at_open_ = (value == 1) != spec_.active_low;
    line_ = std::move(*l);
    running_ = true;
    reader_ = std::thread([this] { read_loop(); });
    return Status::ok();
  }
  Expected<bool> do_read_level() override { return level_at_open_; }
  Status do_close() override {
    running_ = false;
    if (reader_.joinable()) reader_.join();
    line_.reset();
    return Status::ok();
  }

 private:
  void read_loop() {
    const timespec poll{0, 50 * 1000 * 1000};
    while (running_) {
      const int ready = gpiod_line_event_wait(line_->get(), &poll);
      if (ready <= 0) continue;  // timeout (0) or EINTR-like failure: poll again
      gpiod_line_event event{};
      if (gpiod_line_event_read(line_->get(), &event) != 0) continue;
      const bool high = event.event_type == GPIOD_LINE_EVENT_RISING_EDGE;
      const int64_t ts = static_cast<int64_t>(event.ts.tv_sec) * 1000000000 + event.ts.tv_nsec;
      raw_edge(high != spec_.active_low, ts);
    }
  }

  const GpioLineSpec spec_;
  std::unique_ptr<GpiodLine> line_;
  bool level_at_open_ = false;
  std::atomic<bool> running_{false};
  std::thread reader_;
};

std::string gpiod_name(const BackendSpec& spec, const GpioLineSpec& line) {
  return spec.role + " (gpiod " + line.describe() + ")";
}

}  // namespace

Expected<std::unique_ptr<TriggerOutput>> make_gpiod_trigger_output(const BackendSpec& spec,
                                                                   std::chrono::microseconds width) {
  auto line = GpioLineSpec::from_settings(spec.settings);
  if (!line) return line.error();
  return std::unique_ptr<TriggerOutput>(new GpiodOutput<TriggerOutput>(*line, gpiod_name(spec, *line), width));
}

Expected<std::unique_ptr<ButtonInput>> make_gpiod_button_input(const BackendSpec& spec,
                                                               std::chrono::microseconds debounce) {
  auto line = GpioLineSpec::from_settings(spec.settings);
  if (!line) return line.error();
  return std::unique_ptr<ButtonInput>(new GpiodButtonInput(gpiod_name(spec, *line), debounce, *line));
}

Expected<std::unique_ptr<StatusLed>> make_gpiod_status_led(const BackendSpec& spec) {
  auto line = GpioLineSpec::from_settings(spec.settings);
  if (!line) return line.error();
  return std::unique_ptr<StatusLed>(new GpiodOutput<StatusLed>(*line, gpiod_name(spec, *line)));
}

}  // namespace lscal::acquire

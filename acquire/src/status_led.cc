#include "lscal/acquire/status_led.h"

namespace lscal::acquire {

using std::chrono::milliseconds;

const char* to_string(LedPattern pattern) {
  switch (pattern) {
    case LedPattern::kOff: return "off";
    case LedPattern::kOn: return "on";
    case LedPattern::kBlinkSlow: return "blink_slow";
    case LedPattern::kBlinkFast: return "blink_fast";
    case LedPattern::kError: return "error";
    case LedPattern::kScanning: return "scanning";
  }
  return "?";
}

Expected<LedPattern> parse_led_pattern(const std::string& text) {
  for (LedPattern p : {LedPattern::kOff, LedPattern::kOn, LedPattern::kBlinkSlow, LedPattern::kBlinkFast,
                       LedPattern::kError, LedPattern::kScanning}) {
    if (text == to_string(p)) return p;
  }
  return Error(ErrorCode::kInvalidArgument,
               "unknown LED pattern '" + text + "' (use off, on, blink_slow, blink_fast, error or scanning)");
}

const std::vector<LedStep>& led_steps(LedPattern pattern) {
  static const std::vector<LedStep> off{{false, milliseconds(0)}};
  static const std::vector<LedStep> on{{true, milliseconds(0)}};
  static const std::vector<LedStep> slow{{true, milliseconds(500)}, {false, milliseconds(500)}};
  static const std::vector<LedStep> fast{{true, milliseconds(100)}, {false, milliseconds(100)}};
  static const std::vector<LedStep> error{{true, milliseconds(100)},
                                          {false, milliseconds(100)},
                                          {true, milliseconds(100)},
                                          {false, milliseconds(700)}};
  static const std::vector<LedStep> scanning{{true, milliseconds(900)}, {false, milliseconds(100)}};
  switch (pattern) {
    case LedPattern::kOff: return off;
    case LedPattern::kOn: return on;
    case LedPattern::kBlinkSlow: return slow;
    case LedPattern::kBlinkFast: return fast;
    case LedPattern::kError: return error;
    case LedPattern::kScanning: return scanning;
  }
  return off;
}

LedPattern StatusLed::pattern() const {
  std::lock_guard lock(mutex_);
  return pattern_;
}

Status StatusLed::health() const {
  std::lock_guard lock(mutex_);
  return health_;
}

Status StatusLed::on_open() {
  if (Status s = do_set_active(false); !s) return s;
  std::lock_guard lock(mutex_);
  pattern_ = LedPattern::kOff;
  health_ = Status::ok();
  stop_ = false;
  blinker_ = std::thread([this] { pattern_loop(); });
  return Status::ok();
}

Status StatusLed::on_close() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  if (blinker_.joinable()) blinker_.join();
  return do_set_active(false);
}

Status StatusLed::set_pattern(LedPattern pattern) {
  return run_open(DeviceOperation::kConfigure, [&]() -> Status {
    {
      std::lock_guard lock(mutex_);
      if (!health_) return health_;
      pattern_ = pattern;
    }
    changed_.notify_all();
    return Status::ok();
  });
}

void StatusLed::pattern_loop() {
  std::unique_lock lock(mutex_);
  LedPattern shown = pattern_;
  size_t step = 0;
  bool dirty = true;  // apply the current step now
  while (!stop_) {
    if (pattern_ != shown) {
      shown = pattern_;
      step = 0;
      dirty = true;
    }
    const auto& steps = led_steps(shown);
    if (dirty) {
      Status s = do_set_active(steps[step].on);
      if (!s && health_) health_ = s.error().with_context(name());
      dirty = false;
    }
    if (steps.size() == 1) {
      changed_.wait(lock);
      continue;
    }
    const LedPattern before = shown;
    if (!changed_.wait_for(lock, steps[step].duration, [&] { return stop_ || pattern_ != before; })) {
      step = (step + 1) % steps.size();
      dirty = true;
    }
  }
}

}  // namespace lscal::acquire

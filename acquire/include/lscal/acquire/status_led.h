// The status LED device kind: a GPIO output showing a pattern (blinking is timed here, the
// backend only switches the line).
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "lscal/acquire/gpio_device.h"
#include "lscal/calib/core/expected.h"

namespace lscal::acquire {

enum class LedPattern {
  kOff,
  kOn,          // ready
  kBlinkSlow,   // 1 Hz: waiting for the operator
  kBlinkFast,   // 5 Hz: capturing / busy
  kError,       // two short flashes per second
  kScanning,    // on with a short gap each second: a scan is recording (the operator moves the target)
};
const char* to_string(LedPattern pattern);
Expected<LedPattern> parse_led_pattern(const std::string& text);

// One period of a pattern: (on?, duration) steps, repeated; a single step is a steady level.
struct LedStep {
  bool on = false;
  std::chrono::milliseconds duration{0};
};
const std::vector<LedStep>& led_steps(LedPattern pattern);

class StatusLed : public GpioDevice {
 public:
  // open() starts with kOff, close() switches the LED off (gpio_device.h).
  Status set_pattern(LedPattern pattern);
  LedPattern pattern() const;
  // The first error of the backend while blinking (the pattern thread cannot return it).
  Status health() const;

 protected:
  explicit StatusLed(std::string name) : GpioDevice(std::move(name)) {}
  virtual Status do_set_active(bool on) = 0;  // polarity is the backend's business

 private:
  Status on_open() final;
  Status on_close() final;
  void pattern_loop();

  mutable std::mutex mutex_;  // guards the pattern, health and stop_
  std::condition_variable changed_;
  LedPattern pattern_ = LedPattern::kOff;
  bool stop_ = false;
  Status health_;
  std::thread blinker_;
};

}  // namespace lscal::acquire

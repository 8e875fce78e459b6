// In-memory GPIO backends (private to acquire/; built through factory.h): trigger output,
// button input and status LED on lines of an InMemoryGpioChip.
#pragma once

#include <memory>

#include "lscal/acquire/button_input.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/status_led.h"
#include "lscal/acquire/trigger_output.h"

namespace lscal::acquire::sim {

class InMemoryTriggerOutput final : public TriggerOutput {
 public:
  InMemoryTriggerOutput(std::string name, std::chrono::microseconds width, std::shared_ptr<InMemoryGpioLine> line)
      : TriggerOutput(std::move(name), width), line_(std::move(line)) {}
  ~InMemoryTriggerOutput() override { (void)close(); }

 protected:
  Status do_open() override { return Status::ok(); }
  Status do_set_active(bool active) override {
    line_->set_level(active);
    return Status::ok();
  }
  Status do_close() override { return Status::ok(); }

 private:
  std::shared_ptr<InMemoryGpioLine> line_;
};

// The line carries the electrical level; pressed = level != active_low.
class InMemoryButtonInput final : public ButtonInput {
 public:
  InMemoryButtonInput(std::string name, std::chrono::microseconds debounce, std::shared_ptr<InMemoryGpioLine> line,
                      bool active_low)
      : ButtonInput(std::move(name), debounce), line_(std::move(line)), active_low_(active_low) {}
  ~InMemoryButtonInput() override { (void)close(); }

 protected:
  Expected<bool> do_open() override {
    listener_ = line_->add_listener([this](const GpioEdge& e) { raw_edge(e.level != active_low_, e.timestamp_ns); });
    return line_->level() != active_low_;
  }
  Status do_close() override {
    line_->remove_listener(listener_);
    return Status::ok();
  }

 private:
  std::shared_ptr<InMemoryGpioLine> line_;
  const bool active_low_;
  int listener_ = 0;
};

class InMemoryStatusLed final : public StatusLed {
 public:
  InMemoryStatusLed(std::string name, std::shared_ptr<InMemoryGpioLine> line, bool active_low)
      : StatusLed(std::move(name)), line_(std::move(line)), active_low_(active_low) {}
  ~InMemoryStatusLed() override { (void)close(); }

 protected:
  Status do_open() override { return Status::ok(); }
  Status do_set_on(bool on) override {
    line_->set_level(on != active_low_);
    return Status::ok();
  }
  Status do_close() override { return Status::ok(); }

 private:
  std::shared_ptr<InMemoryGpioLine> line_;
  const bool active_low_;
};

}  // namespace lscal::acquire::sim

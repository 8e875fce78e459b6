// GPIO backends on the Linux GPIO character device through libgpiod v1 (1.6, Debian 12)
// (private to acquire/; built through factory.h).
#pragma once

#include <chrono>
#include <memory>

#include "lscal/acquire/button_input.h"
#include "lscal/acquire/factory.h"
#include "lscal/acquire/status_led.h"
#include "lscal/acquire/trigger_output.h"

namespace lscal::acquire {

Expected<std::unique_ptr<TriggerOutput>> make_gpiod_trigger_output(const BackendSpec& spec,
                                                                   std::chrono::microseconds width);
Expected<std::unique_ptr<ButtonInput>> make_gpiod_button_input(const BackendSpec& spec,
                                                               std::chrono::microseconds debounce);
Expected<std::unique_ptr<StatusLed>> make_gpiod_status_led(const BackendSpec& spec);

}  // namespace lscal::acquire

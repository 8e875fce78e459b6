#include "lscal/acquire/device_state.h"

namespace lscal::acquire {

const char* to_string(DeviceState state) {
  switch (state) {
    case DeviceState::kClosed: return "Closed";
    case DeviceState::kOpen: return "Open";
    case DeviceState::kConfigured: return "Configured";
    case DeviceState::kStreaming: return "Streaming";
  }
  return "?";
}

const char* to_string(DeviceOperation operation) {
  switch (operation) {
    case DeviceOperation::kOpen: return "open";
    case DeviceOperation::kConfigure: return "configure";
    case DeviceOperation::kStart: return "start";
    case DeviceOperation::kTrigger: return "trigger";
    case DeviceOperation::kNextCapture: return "next_capture";
    case DeviceOperation::kStop: return "stop";
    case DeviceOperation::kClose: return "close";
  }
  return "?";
}

Transition transition(DeviceState state, DeviceOperation operation) {
  using S = DeviceState;
  using O = DeviceOperation;
  // close() always succeeds; everything else is listed per state.
  if (operation == O::kClose) return {true, S::kClosed, ""};
  switch (state) {
    case S::kClosed:
      if (operation == O::kOpen) return {true, S::kOpen, ""};
      return {false, state, "open the device first"};
    case S::kOpen:
      if (operation == O::kConfigure) return {true, S::kConfigured, ""};
      if (operation == O::kOpen) return {false, state, "it is already open"};
      return {false, state, "configure it first"};
    case S::kConfigured:
      if (operation == O::kConfigure) return {true, S::kConfigured, ""};
      if (operation == O::kStart) return {true, S::kStreaming, ""};
      if (operation == O::kStop) return {true, S::kConfigured, ""};  // already stopped: no-op
      if (operation == O::kOpen) return {false, state, "it is already open"};
      return {false, state, "start streaming first"};
    case S::kStreaming:
      if (operation == O::kTrigger || operation == O::kNextCapture) return {true, S::kStreaming, ""};
      if (operation == O::kStop) return {true, S::kConfigured, ""};
      if (operation == O::kConfigure) return {false, state, "stop streaming before reconfiguring"};
      if (operation == O::kStart) return {false, state, "it is already streaming"};
      return {false, state, "it is already open"};
  }
  return {false, state, "unknown state"};
}

Error refused(const std::string& device, DeviceState state, DeviceOperation operation) {
  const Transition t = transition(state, operation);
  return {ErrorCode::kInvalidArgument, device + ": cannot " + to_string(operation) + " in state " +
                                           to_string(state) + ": " + t.hint};
}

}  // namespace lscal::acquire

#include "lscal/daemon/state_machine.h"

#include <string>

namespace lscal::daemon {

const char* to_string(DaemonState state) {
  switch (state) {
    case DaemonState::kIdle: return "Idle";
    case DaemonState::kArmed: return "Armed";
    case DaemonState::kCapturing: return "Capturing";
    case DaemonState::kMeasuring: return "Measuring";
    case DaemonState::kCalibrating: return "Calibrating";
    case DaemonState::kFault: return "Fault";
  }
  return "?";
}

const char* to_string(Operation operation) {
  switch (operation) {
    case Operation::kStatus: return "status";
    case Operation::kNewSession: return "new-session";
    case Operation::kCapture: return "capture";
    case Operation::kDiscardLast: return "discard-last";
    case Operation::kCalibrate: return "calibrate";
    case Operation::kResult: return "result";
    case Operation::kReplay: return "replay";
    case Operation::kWatch: return "watch";
    case Operation::kShutdown: return "shutdown";
    case Operation::kView: return "view";
    case Operation::kWebToken: return "web-token";
    case Operation::kVerify: return "verify";
  }
  return "?";
}

namespace {
constexpr int kStates = 6;
constexpr int kOperations = 12;

struct Cell {
  bool allowed;
  DaemonState next;
  const char* hint;
};

using S = DaemonState;
constexpr const char* kNeedSession = "start a session first (new-session NAME)";
constexpr const char* kBusy = "the daemon is busy with a capture or calibration; wait for its event and retry";
constexpr const char* kFaulted = "the daemon is in Fault: see status for the error, then new-session NAME to reopen the devices";

// Rows: states in enum order; columns: operations in enum order.
constexpr Cell kTable[kStates][kOperations] = {
    // status            new-session              capture                 discard-last            calibrate                  result              replay                      watch               shutdown            view                web-token           verify
    /* Idle */
    {{true, S::kIdle, ""}, {true, S::kArmed, ""}, {false, S::kIdle, kNeedSession}, {false, S::kIdle, kNeedSession},
     {false, S::kIdle, kNeedSession}, {true, S::kIdle, ""}, {true, S::kCalibrating, ""}, {true, S::kIdle, ""}, {true, S::kIdle, ""}, {true, S::kIdle, ""}, {true, S::kIdle, ""}, {false, S::kIdle, kNeedSession}},
    /* Armed */
    {{true, S::kArmed, ""}, {true, S::kArmed, ""}, {true, S::kCapturing, ""}, {true, S::kArmed, ""},
     {true, S::kCalibrating, ""}, {true, S::kArmed, ""}, {true, S::kCalibrating, ""}, {true, S::kArmed, ""}, {true, S::kArmed, ""}, {true, S::kArmed, ""}, {true, S::kArmed, ""}, {true, S::kCalibrating, ""}},
    /* Capturing */
    {{true, S::kCapturing, ""}, {false, S::kCapturing, kBusy}, {false, S::kCapturing, kBusy}, {false, S::kCapturing, kBusy},
     {false, S::kCapturing, kBusy}, {true, S::kCapturing, ""}, {false, S::kCapturing, kBusy}, {true, S::kCapturing, ""}, {true, S::kCapturing, ""}, {true, S::kCapturing, ""}, {true, S::kCapturing, ""}, {false, S::kCapturing, kBusy}},
    /* Measuring */
    {{true, S::kMeasuring, ""}, {false, S::kMeasuring, kBusy}, {false, S::kMeasuring, kBusy}, {false, S::kMeasuring, kBusy},
     {false, S::kMeasuring, kBusy}, {true, S::kMeasuring, ""}, {false, S::kMeasuring, kBusy}, {true, S::kMeasuring, ""}, {true, S::kMeasuring, ""}, {true, S::kMeasuring, ""}, {true, S::kMeasuring, ""}, {false, S::kMeasuring, kBusy}},
    /* Calibrating */
    {{true, S::kCalibrating, ""}, {false, S::kCalibrating, kBusy}, {false, S::kCalibrating, kBusy}, {false, S::kCalibrating, kBusy},
     {false, S::kCalibrating, kBusy}, {true, S::kCalibrating, ""}, {false, S::kCalibrating, kBusy}, {true, S::kCalibrating, ""}, {true, S::kCalibrating, ""}, {true, S::kCalibrating, ""}, {true, S::kCalibrating, ""}, {false, S::kCalibrating, kBusy}},
    /* Fault */
    {{true, S::kFault, ""}, {true, S::kArmed, ""}, {false, S::kFault, kFaulted}, {false, S::kFault, kFaulted},
     {false, S::kFault, kFaulted}, {true, S::kFault, ""}, {false, S::kFault, kFaulted}, {true, S::kFault, ""}, {true, S::kFault, ""}, {true, S::kFault, ""}, {true, S::kFault, ""}, {false, S::kFault, kFaulted}},
};
}  // namespace

DaemonTransition transition(DaemonState state, Operation operation) {
  const Cell& c = kTable[static_cast<int>(state)][static_cast<int>(operation)];
  return {c.allowed, c.next, c.hint};
}

Error refused(DaemonState state, Operation operation) {
  const DaemonTransition t = transition(state, operation);
  return {ErrorCode::kUnavailable,
          std::string(to_string(operation)) + " refused in state " + to_string(state) + ": " + t.hint};
}

}  // namespace lscal::daemon

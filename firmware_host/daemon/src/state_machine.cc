#include "lscal/daemon/state_machine.h"

#include <array>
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
    case DaemonState::kScanning: return "Scanning";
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
    case Operation::kScan: return "scan";
  }
  return "?";
}

namespace {
constexpr int kStates = 7;
constexpr int kOperations = 13;

struct Cell {
  bool allowed;
  DaemonState next;
  const char* hint;
};

using S = DaemonState;
constexpr const char* kNeedSession = "start a session first (new-session NAME)";
constexpr const char* kBusy = "the daemon is busy with a capture, scan or calibration; wait for its event and retry";
constexpr const char* kFaulted = "the daemon is in Fault: see status for the error, then new-session NAME to reopen the devices";

constexpr Cell ok(S next) { return {true, next, ""}; }
constexpr Cell no(S stay, const char* hint) { return {false, stay, hint}; }

// Rows: states in enum order; columns: operations in enum order. Queries (status, result, watch,
// shutdown, view, web-token) are allowed everywhere and leave the state; a busy state refuses
// every other operation.
using Row = std::array<Cell, kOperations>;
constexpr Row busy(S s) {
  return {ok(s), no(s, kBusy), no(s, kBusy), no(s, kBusy), no(s, kBusy), ok(s), no(s, kBusy), ok(s), ok(s), ok(s), ok(s), no(s, kBusy), no(s, kBusy)};
}
constexpr std::array<Row, kStates> kTable = {{
    // status      new-session     capture                    discard-last               calibrate                  result       replay                    watch        shutdown     view         web-token    verify                     scan
    /* Idle */
    Row{ok(S::kIdle), ok(S::kArmed), no(S::kIdle, kNeedSession), no(S::kIdle, kNeedSession), no(S::kIdle, kNeedSession), ok(S::kIdle), ok(S::kCalibrating), ok(S::kIdle), ok(S::kIdle), ok(S::kIdle), ok(S::kIdle), no(S::kIdle, kNeedSession), no(S::kIdle, kNeedSession)},
    /* Armed */
    Row{ok(S::kArmed), ok(S::kArmed), ok(S::kCapturing), ok(S::kArmed), ok(S::kCalibrating), ok(S::kArmed), ok(S::kCalibrating), ok(S::kArmed), ok(S::kArmed), ok(S::kArmed), ok(S::kArmed), ok(S::kCalibrating), ok(S::kScanning)},
    /* Capturing */ busy(S::kCapturing),
    /* Measuring */ busy(S::kMeasuring),
    /* Calibrating */ busy(S::kCalibrating),
    /* Fault */
    Row{ok(S::kFault), ok(S::kArmed), no(S::kFault, kFaulted), no(S::kFault, kFaulted), no(S::kFault, kFaulted), ok(S::kFault), no(S::kFault, kFaulted), ok(S::kFault), ok(S::kFault), ok(S::kFault), ok(S::kFault), no(S::kFault, kFaulted), no(S::kFault, kFaulted)},
    /* Scanning */ busy(S::kScanning),
}};
}  // namespace

DaemonTransition transition(DaemonState state, Operation operation) {
  const Cell& c = kTable[static_cast<size_t>(state)][static_cast<size_t>(operation)];
  return {c.allowed, c.next, c.hint};
}

Error refused(DaemonState state, Operation operation) {
  const DaemonTransition t = transition(state, operation);
  return {ErrorCode::kUnavailable,
          std::string(to_string(operation)) + " refused in state " + to_string(state) + ": " + t.hint};
}

}  // namespace lscal::daemon

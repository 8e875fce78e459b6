// The daemon's state machine, as a table (docs/daemon.md draws it).
//
//   Idle --new_session--> Armed --capture/button--> Capturing --pair stored--> Measuring --> Armed
//                           |  ^                                                              |
//                           |  +-------------------- calibrated / failed --- Calibrating <----+ (auto: enough)
//                           +--calibrate / verify--> Calibrating
//                           +--scan--> Scanning --scan recorded--> Measuring (its motion) --> Armed
//   (a verify session: each accepted pose starts a verification, as `verify` does)
//   any --device or session failure--> Fault --new_session (reopens the devices)--> Armed
//
// Every control request and the capture button map to an Operation; the loop asks transition()
// before doing anything, and a refusal becomes the error the client sees.
#pragma once

#include "lscal/calib/core/expected.h"

namespace lscal::daemon {

enum class DaemonState { kIdle, kArmed, kCapturing, kMeasuring, kCalibrating, kFault, kScanning };

enum class Operation {
  kStatus,
  kNewSession,
  kCapture,      // a `capture` request or a button press
  kDiscardLast,
  kCalibrate,
  kResult,
  kReplay,
  kWatch,
  kShutdown,
  kView,      // the last pose as the operator sees it (pose_view.h)
  kWebToken,  // the web console's operator token (control socket only)
  kVerify,    // test the session's poses against the rig file's calibration (lscal verify)
  kScan,      // record a scan of the moving target into the session (acquire/scan_recorder.h)
};

const char* to_string(DaemonState state);
const char* to_string(Operation operation);

struct DaemonTransition {
  bool allowed = false;
  // The state entered when the operation starts (unchanged for queries).
  DaemonState next = DaemonState::kIdle;
  const char* hint = "";  // for a refusal: what to do instead
};

DaemonTransition transition(DaemonState state, Operation operation);

// The refusal as an error ("capture refused in state Idle: start a session first (new-session NAME)").
Error refused(DaemonState state, Operation operation);

}  // namespace lscal::daemon

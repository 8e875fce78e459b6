// Exit codes of lscald and lscalctl, and the one place each maps errors onto them (USBGuard style).
#pragma once

#include "lscal/calib/core/expected.h"

namespace lscal::daemon {

enum DaemonExit : int {
  kDaemonOk = 0,
  kDaemonInternal = 1,     // a bug or an unexpected failure
  kDaemonBadConfig = 2,    // usage, unreadable or invalid configuration, pattern or rig file
  kDaemonUnavailable = 3,  // a device cannot be opened, or another lscald holds the control socket
};

inline int daemon_exit_code(const Error& e) {
  switch (e.code) {
    case ErrorCode::kInvalidArgument:
    case ErrorCode::kParse:
    case ErrorCode::kNotFound:
      return kDaemonBadConfig;
    case ErrorCode::kUnavailable:
    case ErrorCode::kTimeout:
    case ErrorCode::kIo:
    case ErrorCode::kNoSpace:
      return kDaemonUnavailable;
    default:
      return kDaemonInternal;
  }
}

enum CtlExit : int {
  kCtlOk = 0,
  kCtlFailed = 1,         // the daemon ran the request and it failed
  kCtlUsage = 2,          // bad command line, or the daemon called the request malformed
  kCtlNoDaemon = 3,       // cannot connect to the control socket
  kCtlRefused = 4,        // not allowed in the daemon's current state
  kCtlQualityFailed = 5,  // a calibration ran but failed its quality checks
  kCtlRecalibrate = 6,    // verify: the rig no longer holds its calibration
  kCtlCannotTest = 7,     // verify: nothing could be tested (no covariance, no redundancy)
};

}  // namespace lscal::daemon

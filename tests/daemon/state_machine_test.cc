// The daemon's state table, cell by cell: which operation each state allows, the state it enters,
// and the error a refusal gives.
#include <gtest/gtest.h>

#include "lscal/daemon/state_machine.h"

namespace lscal::daemon {
namespace {

using S = DaemonState;
using O = Operation;

struct Row {
  S state;
  O operation;
  bool allowed;
  S next;
  const char* hint_contains;  // refusals only
};

const Row kRows[] = {
    {S::kIdle, O::kStatus, true, S::kIdle, ""},
    {S::kIdle, O::kNewSession, true, S::kArmed, ""},
    {S::kIdle, O::kCapture, false, S::kIdle, "new-session"},
    {S::kIdle, O::kDiscardLast, false, S::kIdle, "new-session"},
    {S::kIdle, O::kCalibrate, false, S::kIdle, "new-session"},
    {S::kIdle, O::kResult, true, S::kIdle, ""},
    {S::kIdle, O::kReplay, true, S::kCalibrating, ""},
    {S::kIdle, O::kWatch, true, S::kIdle, ""},
    {S::kIdle, O::kShutdown, true, S::kIdle, ""},
    {S::kIdle, O::kView, true, S::kIdle, ""},
    {S::kIdle, O::kWebToken, true, S::kIdle, ""},
    {S::kIdle, O::kVerify, false, S::kIdle, "new-session"},
    {S::kIdle, O::kScan, false, S::kIdle, "new-session"},

    {S::kArmed, O::kStatus, true, S::kArmed, ""},
    {S::kArmed, O::kNewSession, true, S::kArmed, ""},
    {S::kArmed, O::kCapture, true, S::kCapturing, ""},
    {S::kArmed, O::kDiscardLast, true, S::kArmed, ""},
    {S::kArmed, O::kCalibrate, true, S::kCalibrating, ""},
    {S::kArmed, O::kResult, true, S::kArmed, ""},
    {S::kArmed, O::kReplay, true, S::kCalibrating, ""},
    {S::kArmed, O::kWatch, true, S::kArmed, ""},
    {S::kArmed, O::kShutdown, true, S::kArmed, ""},
    {S::kArmed, O::kView, true, S::kArmed, ""},
    {S::kArmed, O::kWebToken, true, S::kArmed, ""},
    {S::kArmed, O::kVerify, true, S::kCalibrating, ""},
    {S::kArmed, O::kScan, true, S::kScanning, ""},

    {S::kCapturing, O::kStatus, true, S::kCapturing, ""},
    {S::kCapturing, O::kNewSession, false, S::kCapturing, "busy"},
    {S::kCapturing, O::kCapture, false, S::kCapturing, "busy"},
    {S::kCapturing, O::kDiscardLast, false, S::kCapturing, "busy"},
    {S::kCapturing, O::kCalibrate, false, S::kCapturing, "busy"},
    {S::kCapturing, O::kResult, true, S::kCapturing, ""},
    {S::kCapturing, O::kReplay, false, S::kCapturing, "busy"},
    {S::kCapturing, O::kWatch, true, S::kCapturing, ""},
    {S::kCapturing, O::kShutdown, true, S::kCapturing, ""},
    {S::kCapturing, O::kView, true, S::kCapturing, ""},
    {S::kCapturing, O::kWebToken, true, S::kCapturing, ""},
    {S::kCapturing, O::kVerify, false, S::kCapturing, "busy"},
    {S::kCapturing, O::kScan, false, S::kCapturing, "busy"},

    {S::kMeasuring, O::kStatus, true, S::kMeasuring, ""},
    {S::kMeasuring, O::kNewSession, false, S::kMeasuring, "busy"},
    {S::kMeasuring, O::kCapture, false, S::kMeasuring, "busy"},
    {S::kMeasuring, O::kDiscardLast, false, S::kMeasuring, "busy"},
    {S::kMeasuring, O::kCalibrate, false, S::kMeasuring, "busy"},
    {S::kMeasuring, O::kResult, true, S::kMeasuring, ""},
    {S::kMeasuring, O::kReplay, false, S::kMeasuring, "busy"},
    {S::kMeasuring, O::kWatch, true, S::kMeasuring, ""},
    {S::kMeasuring, O::kShutdown, true, S::kMeasuring, ""},
    {S::kMeasuring, O::kView, true, S::kMeasuring, ""},
    {S::kMeasuring, O::kWebToken, true, S::kMeasuring, ""},
    {S::kMeasuring, O::kVerify, false, S::kMeasuring, "busy"},
    {S::kMeasuring, O::kScan, false, S::kMeasuring, "busy"},

    {S::kCalibrating, O::kStatus, true, S::kCalibrating, ""},
    {S::kCalibrating, O::kNewSession, false, S::kCalibrating, "busy"},
    {S::kCalibrating, O::kCapture, false, S::kCalibrating, "busy"},
    {S::kCalibrating, O::kDiscardLast, false, S::kCalibrating, "busy"},
    {S::kCalibrating, O::kCalibrate, false, S::kCalibrating, "busy"},
    {S::kCalibrating, O::kResult, true, S::kCalibrating, ""},
    {S::kCalibrating, O::kReplay, false, S::kCalibrating, "busy"},
    {S::kCalibrating, O::kWatch, true, S::kCalibrating, ""},
    {S::kCalibrating, O::kShutdown, true, S::kCalibrating, ""},
    {S::kCalibrating, O::kView, true, S::kCalibrating, ""},
    {S::kCalibrating, O::kWebToken, true, S::kCalibrating, ""},
    {S::kCalibrating, O::kVerify, false, S::kCalibrating, "busy"},
    {S::kCalibrating, O::kScan, false, S::kCalibrating, "busy"},

    {S::kFault, O::kStatus, true, S::kFault, ""},
    {S::kFault, O::kNewSession, true, S::kArmed, ""},
    {S::kFault, O::kCapture, false, S::kFault, "Fault"},
    {S::kFault, O::kDiscardLast, false, S::kFault, "Fault"},
    {S::kFault, O::kCalibrate, false, S::kFault, "Fault"},
    {S::kFault, O::kResult, true, S::kFault, ""},
    {S::kFault, O::kReplay, false, S::kFault, "Fault"},
    {S::kFault, O::kWatch, true, S::kFault, ""},
    {S::kFault, O::kShutdown, true, S::kFault, ""},
    {S::kFault, O::kView, true, S::kFault, ""},
    {S::kFault, O::kWebToken, true, S::kFault, ""},
    {S::kFault, O::kVerify, false, S::kFault, "Fault"},
    {S::kFault, O::kScan, false, S::kFault, "Fault"},

    {S::kScanning, O::kStatus, true, S::kScanning, ""},
    {S::kScanning, O::kNewSession, false, S::kScanning, "busy"},
    {S::kScanning, O::kCapture, false, S::kScanning, "busy"},
    {S::kScanning, O::kDiscardLast, false, S::kScanning, "busy"},
    {S::kScanning, O::kCalibrate, false, S::kScanning, "busy"},
    {S::kScanning, O::kResult, true, S::kScanning, ""},
    {S::kScanning, O::kReplay, false, S::kScanning, "busy"},
    {S::kScanning, O::kWatch, true, S::kScanning, ""},
    {S::kScanning, O::kShutdown, true, S::kScanning, ""},
    {S::kScanning, O::kView, true, S::kScanning, ""},
    {S::kScanning, O::kWebToken, true, S::kScanning, ""},
    {S::kScanning, O::kVerify, false, S::kScanning, "busy"},
    {S::kScanning, O::kScan, false, S::kScanning, "busy"},
};

TEST(DaemonStateMachine, EveryCellOfTheTable) {
  EXPECT_EQ(std::size(kRows), 7u * 13u);  // every state x every operation
  for (const Row& row : kRows) {
    SCOPED_TRACE(std::string(to_string(row.state)) + " x " + to_string(row.operation));
    const DaemonTransition t = transition(row.state, row.operation);
    EXPECT_EQ(t.allowed, row.allowed);
    EXPECT_EQ(t.next, row.next);
    if (!row.allowed) {
      const Error e = refused(row.state, row.operation);
      EXPECT_EQ(e.code, ErrorCode::kUnavailable);
      EXPECT_NE(e.message.find(to_string(row.operation)), std::string::npos) << e.message;
      EXPECT_NE(e.message.find(to_string(row.state)), std::string::npos) << e.message;
      EXPECT_NE(e.message.find(row.hint_contains), std::string::npos) << e.message;
    }
  }
}

}  // namespace
}  // namespace lscal::daemon

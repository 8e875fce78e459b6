// The camera state machine, as a table: every (state, operation) pair, allowed or refused, and
// the same table driven through a real (simulated) device.
#include <memory>

#include <gtest/gtest.h>

#include "lscal/acquire/device_state.h"
#include "lscal/acquire/factory.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/scene_renderer.h"
#include "test_renderer.h"

namespace lscal::acquire {
namespace {

using S = DeviceState;
using O = DeviceOperation;

struct Row {
  S state;
  O op;
  bool allowed;
  S next;
};

// Written out by hand from the diagram in device_state.h.
const Row kTable[] = {
    {S::kClosed, O::kOpen, true, S::kOpen},
    {S::kClosed, O::kConfigure, false, S::kClosed},
    {S::kClosed, O::kStart, false, S::kClosed},
    {S::kClosed, O::kTrigger, false, S::kClosed},
    {S::kClosed, O::kNextCapture, false, S::kClosed},
    {S::kClosed, O::kStop, false, S::kClosed},
    {S::kClosed, O::kClose, true, S::kClosed},
    {S::kOpen, O::kOpen, false, S::kOpen},
    {S::kOpen, O::kConfigure, true, S::kConfigured},
    {S::kOpen, O::kStart, false, S::kOpen},
    {S::kOpen, O::kTrigger, false, S::kOpen},
    {S::kOpen, O::kNextCapture, false, S::kOpen},
    {S::kOpen, O::kStop, false, S::kOpen},
    {S::kOpen, O::kClose, true, S::kClosed},
    {S::kConfigured, O::kOpen, false, S::kConfigured},
    {S::kConfigured, O::kConfigure, true, S::kConfigured},
    {S::kConfigured, O::kStart, true, S::kStreaming},
    {S::kConfigured, O::kTrigger, false, S::kConfigured},
    {S::kConfigured, O::kNextCapture, false, S::kConfigured},
    {S::kConfigured, O::kStop, true, S::kConfigured},
    {S::kConfigured, O::kClose, true, S::kClosed},
    {S::kStreaming, O::kOpen, false, S::kStreaming},
    {S::kStreaming, O::kConfigure, false, S::kStreaming},
    {S::kStreaming, O::kStart, false, S::kStreaming},
    {S::kStreaming, O::kTrigger, true, S::kStreaming},
    {S::kStreaming, O::kNextCapture, true, S::kStreaming},
    {S::kStreaming, O::kStop, true, S::kConfigured},
    {S::kStreaming, O::kClose, true, S::kClosed},
};

TEST(DeviceStateTable, EveryCellMatchesTheDiagram) {
  for (const Row& row : kTable) {
    const Transition t = transition(row.state, row.op);
    SCOPED_TRACE(std::string(to_string(row.state)) + " / " + to_string(row.op));
    EXPECT_EQ(t.allowed, row.allowed);
    if (t.allowed) EXPECT_EQ(t.next, row.next);
    else EXPECT_STRNE(t.hint, "");
  }
  EXPECT_EQ(std::size(kTable), 4u * 7u);  // every cell listed
}

// A simulated line-scan camera put into `state` through the public API.
class DeviceInState {
 public:
  DeviceInState() {
    BackendContext ctx;
    ctx.renderer = std::make_shared<testing::CodedRenderer>(64, 8, 8);
    ctx.scene_operator = std::make_shared<SimulatedOperator>(testing::coded_poses(1));
    BackendSpec spec{"line_camera", "simulated", Settings("line_camera (simulated)", {})};
    camera = make_line_scan_camera(spec, ctx).value();
    config.width = 64;
    config.lines_per_capture = 2;
  }
  Status reach(S state) {
    if (state == S::kClosed) return Status::ok();
    Status s = camera->open();
    if (!s || state == S::kOpen) return s;
    s = camera->configure(config);
    if (!s || state == S::kConfigured) return s;
    return camera->start();
  }
  Status apply(O op) {
    switch (op) {
      case O::kOpen: return camera->open();
      case O::kConfigure: return camera->configure(config);
      case O::kStart: return camera->start();
      case O::kTrigger: return camera->trigger();
      case O::kNextCapture: {
        Status triggered = camera->state() == S::kStreaming ? camera->trigger() : Status::ok();
        if (!triggered) return triggered;
        auto c = camera->next_capture(std::chrono::milliseconds(2000));
        return c ? Status::ok() : Status(c.error());
      }
      case O::kStop: return camera->stop();
      case O::kClose: return camera->close();
    }
    return Status::ok();
  }
  std::unique_ptr<LineScanCameraDevice> camera;
  LineScanConfig config;
};

TEST(DeviceStateTable, ADeviceFollowsTheTable) {
  for (const Row& row : kTable) {
    SCOPED_TRACE(std::string(to_string(row.state)) + " / " + to_string(row.op));
    DeviceInState d;
    ASSERT_TRUE(d.reach(row.state));
    ASSERT_EQ(d.camera->state(), row.state);
    Status s = d.apply(row.op);
    EXPECT_EQ(static_cast<bool>(s), row.allowed) << (s ? "" : s.error().message);
    EXPECT_EQ(d.camera->state(), row.allowed ? row.next : row.state);
    if (!s) {
      // The refusal names the device, the operation and the state.
      EXPECT_NE(s.error().message.find("line_camera (simulated)"), std::string::npos) << s.error().message;
      EXPECT_NE(s.error().message.find(to_string(row.op)), std::string::npos) << s.error().message;
      EXPECT_NE(s.error().message.find(to_string(row.state)), std::string::npos) << s.error().message;
    }
  }
}

TEST(DeviceStateTable, SoftwareTriggerRefusedWhenConfiguredForHardwareTrigger) {
  DeviceInState d;
  d.config.trigger = TriggerSource::kFreeRunning;
  d.config.frame_rate_hz = 10;
  ASSERT_TRUE(d.reach(S::kStreaming));
  Status s = d.camera->trigger();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("trigger"), std::string::npos);
  EXPECT_NE(s.error().message.find("FreeRunning"), std::string::npos);
}

}  // namespace
}  // namespace lscal::acquire

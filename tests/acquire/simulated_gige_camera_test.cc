// The simulated rig with a simulated GigE Vision line camera: the factory starts Aravis's fake
// camera rendering the calibration renderer's line profile at the operator's pose, and the real
// Aravis backend captures it over loopback (in the private namespace of netns_main.cc). Line0 is
// driven by the rig's in-memory trigger output, as on the real harness.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include <gtest/gtest.h>

#include "lscal/acquire/calib_scene_renderer.h"
#include "lscal/acquire/factory.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/simulated_gige_camera.h"
#include "lscal/acquire/stereo_capture.h"
#include "support/netns.h"
#include "rig_fixture.h"

namespace lscal::acquire {
namespace {

using std::chrono::milliseconds;

using testing::identical;

// As config/simulated.yaml would say it: both cameras on the in-memory trigger line.
constexpr const char* kRigYaml = R"(
line_camera:  { backend: aravis, simulated_camera: true, width: 2048, lines_per_capture: 8,
                pixel_format: Mono8, trigger: Line0, trigger_line: trigger, watchdog_ms: 500 }
frame_camera: { backend: simulated, pixel_format: GREY, external_trigger: true, trigger_line: trigger,
                width: 1600, height: 1200 }
trigger:      { backend: in_memory, line: trigger, pulse_width_us: 100 }
button:       { backend: in_memory, line: button }
status_led:   { backend: in_memory, line: status_led }
)";

class SimulatedGigeRig : public ::testing::Test {
 protected:
  void SetUp() override {
    LSCAL_REQUIRE_NETNS();
    rig_ = paper_rig();
    options_.seed = 21;
    ctx_.renderer = std::make_shared<CalibSceneRenderer>(rig_, options_);
    poses_ = paper_poses(rig_.pattern, {2, 4, 6});
    ctx_.scene_operator = std::make_shared<SimulatedOperator>(poses_);
    ctx_.gpio = std::make_shared<InMemoryGpioChip>();
    auto config = parse_rig_config(kRigYaml, "test rig");
    ASSERT_TRUE(config) << config.error().message;
    config_ = *config;
  }

  // Opens, configures and starts a camera made by the factory from the configuration.
  template <typename Device, typename Config>
  static ::testing::AssertionResult bring_up(Device& device, const Config& config) {
    for (Status s : {device.open(), device.configure(config), device.start()})
      if (!s) return ::testing::AssertionFailure() << s.error().message;
    return ::testing::AssertionSuccess();
  }

  // What the renderer draws for the k-th line capture (k = 0, 1, ...) at `pose`.
  cv::Mat want_line(const Rigid3d& pose, uint64_t k) const {
    RenderOptions o = options_;
    o.seed = options_.seed + k;
    auto r = render_line_capture(rig_.line_camera, rig_.pattern, pose, 8, o);
    EXPECT_TRUE(r);
    return r ? r->image : cv::Mat();
  }

  static StereoCaptureOptions stereo_options() {
    StereoCaptureOptions so;
    so.line_timeout = milliseconds(10000);  // a frame render takes a while on a loaded machine or under ASan
    so.frame_timeout = milliseconds(20000);
    return so;
  }

  SimulatedRig rig_;
  RenderOptions options_;
  std::vector<Rigid3d> poses_;
  BackendContext ctx_;
  RigConfig config_;
};

TEST_F(SimulatedGigeRig, StereoPairsCarryTheRenderedProfileThenSurviveUnplugAndReplug) {
  auto line = make_line_scan_camera(config_.line_camera, ctx_);
  ASSERT_TRUE(line) << line.error().message;
  auto frame = make_frame_camera(config_.frame_camera, ctx_);
  auto trigger = make_trigger_output(config_.trigger, ctx_);
  ASSERT_TRUE(frame && trigger);
  const std::shared_ptr<SimulatedGigeCamera> sim = ctx_.simulated->line_camera;
  ASSERT_TRUE(sim) << "the factory leaves the fault-injection handle in the context";
  EXPECT_EQ((*line)->name(), "line_camera (aravis 127.0.0.1)");
  auto lc = LineScanConfig::from_settings(config_.line_camera.settings);
  auto fc = FrameCameraConfig::from_settings(config_.frame_camera.settings);
  ASSERT_TRUE(lc && fc);
  ASSERT_TRUE((*trigger)->open());
  ASSERT_TRUE(bring_up(**line, *lc));
  ASSERT_TRUE(bring_up(**frame, *fc));

  uint64_t line_renders = 0;
  std::chrono::steady_clock::time_point unplugged;
  {
    StereoCapture stereo(**line, **frame, trigger->get(), stereo_options());
    for (size_t k = 0; k < poses_.size(); ++k) {
      auto pair = stereo.capture();
      ASSERT_TRUE(pair) << pair.error().message;
      ASSERT_TRUE(pair->line.ok()) << pair->line.detail;
      EXPECT_TRUE(identical(pair->line.image, want_line(poses_[k], line_renders))) << "pose " << k;
      ++line_renders;
      EXPECT_GT(pair->line_latency_ns, 0);
      ctx_.scene_operator->advance();
    }
    EXPECT_EQ(sim->frames_rendered(), line_renders);
    EXPECT_EQ(sim->line_triggers_fired(), poses_.size()) << "every trigger pulse fired one Line0 frame";
    EXPECT_FALSE(sim->last_render_error().has_value());

    // Unplug: the next pair fails, and the backend reports control lost within a bounded time.
    unplugged = std::chrono::steady_clock::now();
    ASSERT_TRUE(sim->unplug());
    EXPECT_FALSE(sim->plugged());
    auto lost_pair = stereo.capture();
    EXPECT_FALSE(lost_pair);
  }
  // Drain what was in flight until the loss is reported (the watchdog: 500 ms without buffers,
  // then one GVCP read with Aravis's retries); a generous bound, CI machines are loaded.
  while (!(*line)->control_lost() && std::chrono::steady_clock::now() - unplugged < std::chrono::seconds(15))
    (void)(*line)->next_capture(milliseconds(200));
  const double lost_after_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - unplugged).count();
  ASSERT_TRUE((*line)->control_lost().has_value()) << "no control lost 15 s after unplugging";
  std::printf("control lost %.2f s after unplugging the simulated camera\n", lost_after_s);
  RecordProperty("control_lost_after_s", std::to_string(lost_after_s));
  EXPECT_NE((*line)->control_lost()->message.find("control lost"), std::string::npos);
  EXPECT_FALSE((*line)->trigger());

  // Replug: a fresh camera (registers at their defaults); close, open and configure again.
  ASSERT_TRUE(sim->replug());
  EXPECT_TRUE(sim->plugged());
  ASSERT_TRUE((*line)->close());
  ASSERT_TRUE(bring_up(**line, *lc)) << "the backend reopens the replugged camera";
  (void)(*frame)->discard_pending();
  StereoCapture again(**line, **frame, trigger->get(), stereo_options());
  auto pair = again.capture();
  ASSERT_TRUE(pair) << pair.error().message;
  ASSERT_TRUE(pair->line.ok()) << pair->line.detail;
  EXPECT_TRUE(identical(pair->line.image, want_line(ctx_.scene_operator->pose(), line_renders)));
  RecordProperty("line_latency_ms_after_replug", std::to_string(pair->line_latency_ns / 1e6));
}

// A camera power-cycled between two buffers comes back with its registers at their defaults and
// grants control to no one: the backend's watchdog reads the control channel privilege and reports
// control lost (Aravis's heartbeat would say so only after its own period), and the camera reopens.
TEST_F(SimulatedGigeRig, APowerCycleWhileStreamingIsControlLostAndTheCameraReopens) {
  auto cam = make_line_scan_camera(config_.line_camera, ctx_);
  ASSERT_TRUE(cam) << cam.error().message;
  const std::shared_ptr<SimulatedGigeCamera> sim = ctx_.simulated->line_camera;
  ASSERT_TRUE(sim);
  const LineScanConfig c = testing::SimRig::line_config(TriggerSource::kSoftware, 8);
  ASSERT_TRUE(bring_up(**cam, c));
  ASSERT_TRUE((*cam)->trigger());
  auto before = (*cam)->next_capture(milliseconds(5000));
  ASSERT_TRUE(before && before->ok()) << (before ? before->detail : before.error().message);

  ASSERT_TRUE(sim->unplug());
  ASSERT_TRUE(sim->replug());  // at once: every register read still succeeds
  const auto replugged = std::chrono::steady_clock::now();
  Expected<Capture> got = Capture{};
  do {
    got = (*cam)->next_capture(milliseconds(200));
  } while ((got || got.error().code == ErrorCode::kTimeout) &&
           std::chrono::steady_clock::now() - replugged < std::chrono::seconds(10));
  ASSERT_FALSE(got) << "no control lost 10 s after a power cycle";
  EXPECT_EQ(got.error().code, ErrorCode::kUnavailable);
  EXPECT_NE(got.error().message.find("no longer grants this host control"), std::string::npos) << got.error().message;
  EXPECT_NE(got.error().message.find("close and open it again"), std::string::npos) << got.error().message;
  std::printf("power cycle reported %.2f s after the replug\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - replugged).count());

  ASSERT_TRUE((*cam)->close());
  ASSERT_TRUE(bring_up(**cam, c)) << "the backend reopens the power-cycled camera";
  ASSERT_TRUE((*cam)->trigger());
  auto after = (*cam)->next_capture(milliseconds(5000));
  ASSERT_TRUE(after && after->ok()) << (after ? after->detail : after.error().message);
  EXPECT_FALSE((*cam)->control_lost().has_value());
}

// The backend copies each buffer into a pooled image (as many as stream buffers) that is reused
// only once the consumer has dropped it: captures a consumer keeps are never overwritten.
TEST_F(SimulatedGigeRig, CapturesKeptByTheConsumerAreNeverOverwritten) {
  constexpr int kKept = 40;  // more than the 16 pooled images
  auto coded = std::make_shared<testing::CodedRenderer>(testing::SimRig::kLineWidth, 8, 8);
  BackendContext ctx;
  ctx.renderer = coded;
  ctx.scene_operator = std::make_shared<SimulatedOperator>(testing::coded_poses(kKept));
  auto cam = make_line_scan_camera(
      testing::spec("line_camera", "aravis", {{"simulated_camera", "true"}, {"watchdog_ms", "500"}}), ctx);
  ASSERT_TRUE(cam) << cam.error().message;
  LineScanConfig c = testing::SimRig::line_config(TriggerSource::kSoftware, 4);
  ASSERT_TRUE(bring_up(**cam, c));
  std::vector<Capture> kept;
  for (int k = 0; k < kKept; ++k) {
    ASSERT_TRUE((*cam)->trigger());
    auto got = (*cam)->next_capture(milliseconds(5000));
    ASSERT_TRUE(got) << got.error().message;
    ASSERT_TRUE(got->ok()) << got->detail;
    kept.push_back(std::move(*got));
    ctx.scene_operator->advance();
  }
  for (int k = 0; k < kKept; ++k)
    EXPECT_TRUE(testing::is_line_profile(kept[k].image, testing::CodedRenderer::code(testing::coded_poses(kKept)[k]), 4))
        << "capture " << k;
  kept.clear();
  // Dropped images are recycled: the next captures still carry the right pose.
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE((*cam)->trigger());
    auto got = (*cam)->next_capture(milliseconds(5000));
    ASSERT_TRUE(got && got->ok());
    EXPECT_TRUE(testing::is_line_profile(got->image, testing::CodedRenderer::code(ctx.scene_operator->pose()), 4));
  }
}

// Mono12 (unpacked, 2 bytes) and Mono12Packed (GigE Vision, 3 bytes per 2 pixels) end to end: the
// fake sends the renderer's 12-bit capture in that format and the backend delivers the same values.
TEST_F(SimulatedGigeRig, TwelveBitFormatsArriveByteExact) {
  RenderOptions twelve = options_;
  twelve.bit_depth = 12;
  BackendContext ctx;
  ctx.renderer = std::make_shared<CalibSceneRenderer>(rig_, twelve);
  ctx.scene_operator = std::make_shared<SimulatedOperator>(poses_);
  auto cam = make_line_scan_camera(
      testing::spec("line_camera", "aravis", {{"simulated_camera", "true"}, {"watchdog_ms", "500"}}), ctx);
  ASSERT_TRUE(cam) << cam.error().message;
  uint64_t k = 0;
  for (LinePixelFormat f : {LinePixelFormat::kMono12, LinePixelFormat::kMono12Packed}) {
    SCOPED_TRACE(to_string(f));
    LineScanConfig c;
    c.width = 2048;
    c.lines_per_capture = 8;
    c.pixel_format = f;
    c.trigger = TriggerSource::kSoftware;
    ASSERT_TRUE(bring_up(**cam, c));
    for (int i = 0; i < 3; ++i, ++k) {
      ASSERT_TRUE((*cam)->trigger());
      auto got = (*cam)->next_capture(milliseconds(5000));
      ASSERT_TRUE(got) << got.error().message;
      ASSERT_TRUE(got->ok()) << got->detail;
      RenderOptions o = twelve;
      o.seed = twelve.seed + k;
      auto want = render_line_capture(rig_.line_camera, rig_.pattern, poses_[0], 8, o);
      ASSERT_TRUE(want);
      double max_value = 0;
      cv::minMaxLoc(want->image, nullptr, &max_value);
      EXPECT_GT(max_value, 255.0) << "a 12-bit render uses more than 8 bits";
      EXPECT_LE(max_value, 4095.0);
      EXPECT_TRUE(identical(got->image, want->image)) << "capture " << k;
    }
    ASSERT_TRUE((*cam)->close());
  }
}

TEST_F(SimulatedGigeRig, FactoryErrorsNameTheSetting) {
  BackendSpec spec = config_.line_camera;
  BackendContext no_renderer;
  auto missing = make_line_scan_camera(spec, no_renderer);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("renderer"), std::string::npos) << missing.error().message;

  BackendSpec remote = spec;
  remote.settings.set("address", "192.168.10.2");
  auto not_loopback = make_line_scan_camera(remote, ctx_);
  ASSERT_FALSE(not_loopback);
  EXPECT_NE(not_loopback.error().message.find("loopback"), std::string::npos) << not_loopback.error().message;

  BackendSpec real = testing::spec("line_camera", "aravis", {{"address", "127.0.0.1"}, {"trigger_line", "t"}});
  auto stray = make_line_scan_camera(real, ctx_);
  ASSERT_FALSE(stray);
  EXPECT_NE(stray.error().message.find("trigger_line"), std::string::npos) << stray.error().message;
}

TEST_F(SimulatedGigeRig, RefusesToStartWithANonLoopbackInterface) {
  // A tun device exists only in this private namespace and goes with it.
  if (std::system("ip tuntap add dev lscaltun0 mode tun 2>/dev/null") != 0)
    GTEST_SKIP() << "cannot create a tun interface in the namespace";
  auto started = SimulatedGigeCamera::start({}, ctx_.renderer, ctx_.scene_operator, ctx_.gpio);
  const Status removed = std::system("ip tuntap del dev lscaltun0 mode tun") == 0
                             ? Status::ok()
                             : Status(Error(ErrorCode::kInternal, "could not remove lscaltun0"));
  ASSERT_FALSE(started);
  EXPECT_NE(started.error().message.find("lscaltun0"), std::string::npos) << started.error().message;
  EXPECT_NE(started.error().message.find("unshare -n"), std::string::npos) << started.error().message;
  EXPECT_TRUE(removed);
  EXPECT_TRUE(check_private_loopback_network("test"));
}

}  // namespace
}  // namespace lscal::acquire

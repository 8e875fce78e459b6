// The Aravis backend against Aravis's own fake GigE Vision camera, in-process, over loopback in
// a private network namespace. The fake camera's fill pattern is the calibration renderer's line
// profile, so every received byte can be checked.
#include <arv.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "lscal/acquire/factory.h"
#include "lscal/calib/simulate/render.h"
#include "lscal/calib/simulate/simulation.h"
#include "support/netns.h"
#include "rig_fixture.h"

namespace lscal::acquire {
namespace {

using std::chrono::milliseconds;

// The fake camera's fill pattern: captures of the paper's pattern at pose M_4 drawn by the
// calibration core's renderer (lscal/calib/simulate/render.h) for the 2048-pixel sensor, with noise, so
// every line differs; row r of a capture is row r of these images.
struct Profiles {
  cv::Mat mono8, mono16;  // 1024 lines x 2048
  std::string error;
  Profiles() {
    const SimulatedRig rig = paper_rig();
    RenderOptions o;
    o.seed = 11;
    auto eight = render_line_capture(rig.line_camera, rig.pattern, paper_pose(rig.pattern, 4), 1024, o);
    o.bit_depth = 16;
    auto sixteen = render_line_capture(rig.line_camera, rig.pattern, paper_pose(rig.pattern, 4), 1024, o);
    if (!eight || !sixteen) {
      error = !eight ? eight.error().message : sixteen.error().message;
      return;
    }
    mono8 = eight->image;
    mono16 = sixteen->image;
  }
};
const Profiles& profiles() {
  static const Profiles p;
  return p;
}

void fill_profile(ArvBuffer* buffer, void* /*user*/, guint32 /*exposure*/, guint32 /*gain*/, ArvPixelFormat format) {
  // arv_buffer_get_data() reports size 0 inside this callback: bound writes by the geometry.
  const int w = arv_buffer_get_image_width(buffer);
  const int h = arv_buffer_get_image_height(buffer);
  auto* data = static_cast<guint8*>(const_cast<void*>(arv_buffer_get_data(buffer, nullptr)));
  const cv::Mat& src = format == ARV_PIXEL_FORMAT_MONO_16 ? profiles().mono16 : profiles().mono8;
  if (data == nullptr || w <= 0 || h <= 0 || w > src.cols || h > src.rows) return;
  const size_t row_bytes = static_cast<size_t>(w) * src.elemSize();
  for (int r = 0; r < h; ++r) std::memcpy(data + row_bytes * static_cast<size_t>(r), src.ptr(r), row_bytes);
}

::testing::AssertionResult is_profile(const cv::Mat& img, int width, int lines, bool sixteen) {
  const cv::Mat& src = sixteen ? profiles().mono16 : profiles().mono8;
  if (img.rows != lines || img.cols != width || img.type() != src.type())
    return ::testing::AssertionFailure() << "shape " << img.cols << "x" << img.rows << " type " << img.type();
  const cv::Mat want = src(cv::Rect(0, 0, width, lines));
  const int differing = cv::countNonZero(img != want);
  if (differing != 0) return ::testing::AssertionFailure() << differing << " pixels differ";
  return ::testing::AssertionSuccess();
}

class FakeCamera {
 public:
  FakeCamera() {
    camera_ = arv_gv_fake_camera_new_full("127.0.0.1", "LSCAL01", nullptr);
    if (camera_ != nullptr && arv_gv_fake_camera_is_running(camera_)) {
      arv_fake_camera_set_fill_pattern(arv_gv_fake_camera_get_fake_camera(camera_), fill_profile, nullptr);
    }
  }
  ~FakeCamera() { stop(); }
  bool running() const { return camera_ != nullptr && arv_gv_fake_camera_is_running(camera_); }
  void set_loss(double ratio) { g_object_set(camera_, "gvsp-lost-ratio", ratio, nullptr); }
  void stop() { g_clear_object(&camera_); }
  ArvFakeCamera* registers() { return arv_gv_fake_camera_get_fake_camera(camera_); }

 private:
  ArvGvFakeCamera* camera_ = nullptr;
};

class AravisFake : public ::testing::Test {
 protected:
  void SetUp() override {
    LSCAL_REQUIRE_NETNS();
    ASSERT_TRUE(profiles().error.empty()) << profiles().error;
    ASSERT_EQ(profiles().mono8.cols, 2048);
    fake_ = std::make_unique<FakeCamera>();
    ASSERT_TRUE(fake_->running()) << "the in-process fake GigE camera did not start on 127.0.0.1";
  }
  std::unique_ptr<LineScanCameraDevice> open(std::map<std::string, std::string> settings = {{"address", "127.0.0.1"}}) {
    auto c = make_line_scan_camera(testing::spec("line_camera", "aravis", std::move(settings)));
    EXPECT_TRUE(c) << c.error().message;
    if (!c) return nullptr;
    Status s = (*c)->open();
    EXPECT_TRUE(s) << (s ? "" : s.error().message);
    return std::move(c).value();
  }
  static LineScanConfig config(int width, int lines, LinePixelFormat f, TriggerSource t = TriggerSource::kSoftware) {
    LineScanConfig c;
    c.width = width;
    c.lines_per_capture = lines;
    c.pixel_format = f;
    c.trigger = t;
    c.frame_rate_hz = 1000.0;
    return c;
  }
  std::unique_ptr<FakeCamera> fake_;
};

TEST_F(AravisFake, RenderedProfileArrivesByteExact) {
  struct Case {
    int lines;
    LinePixelFormat format;
    int captures;
  };
  for (const Case& k : {Case{1, LinePixelFormat::kMono8, 50}, Case{64, LinePixelFormat::kMono8, 20},
                        Case{1024, LinePixelFormat::kMono8, 10}, Case{1, LinePixelFormat::kMono16, 50},
                        Case{64, LinePixelFormat::kMono16, 20}, Case{1024, LinePixelFormat::kMono16, 5}}) {
    SCOPED_TRACE("2048x" + std::to_string(k.lines) + " " + to_string(k.format));
    auto cam = open();
    ASSERT_TRUE(cam);
    Status s = cam->configure(config(2048, k.lines, k.format));
    ASSERT_TRUE(s) << s.error().message;
    ASSERT_TRUE(cam->start());
    const bool sixteen = k.format == LinePixelFormat::kMono16;
    // Aravis's fake sends each frame as one unpaced burst and ignores resend requests, so when the
    // loaded host stalls its thread mid-frame for longer than the frame retention (100 ms) that
    // frame is lost: a failed buffer, never bad data. Such a frame is triggered again.
    int exact = 0, good = 0, failed = 0;
    for (int attempt = 0; good < k.captures && attempt < 10 * k.captures; ++attempt) {
      ASSERT_TRUE(cam->trigger());
      auto c = cam->next_capture(milliseconds(3000));
      ASSERT_TRUE(c) << c.error().message;
      if (!c->ok()) {
        ++failed;
        EXPECT_TRUE(c->image.empty());
        continue;
      }
      ++good;
      exact += is_profile(c->image, 2048, k.lines, sixteen) ? 1 : 0;
      EXPECT_GT(c->device_timestamp_ns, 0);
    }
    EXPECT_EQ(good, k.captures) << failed << " frames lost";
    EXPECT_EQ(exact, good);
    EXPECT_EQ(cam->stats().failed(), static_cast<uint64_t>(failed));
    if (failed > 0) std::printf("2048x%d %s: %d frames lost and triggered again\n", k.lines, to_string(k.format), failed);
    ASSERT_TRUE(cam->close());
  }
}

TEST_F(AravisFake, ExactlyOneCapturePerSoftwareTrigger) {
  auto cam = open();
  ASSERT_TRUE(cam);
  ASSERT_TRUE(cam->configure(config(2048, 1, LinePixelFormat::kMono8)));
  ASSERT_TRUE(cam->start());
  EXPECT_FALSE(cam->next_capture(milliseconds(300))) << "a buffer arrived without a trigger";
  constexpr int kTriggers = 500;
  uint64_t last_sequence = 0;
  for (int i = 0; i < kTriggers; ++i) {
    ASSERT_TRUE(cam->trigger());
    auto c = cam->next_capture(milliseconds(3000));
    ASSERT_TRUE(c) << "trigger " << i + 1 << ": " << c.error().message;
    ASSERT_TRUE(c->ok()) << c->detail;
    if (i > 0) {
      ASSERT_EQ(c->sequence, last_sequence + 1) << "frame ids must advance by one per trigger";
    }
    last_sequence = c->sequence;
  }
  EXPECT_FALSE(cam->next_capture(milliseconds(300))) << "an extra buffer arrived";
  const CaptureStats st = cam->stats();
  EXPECT_EQ(st.triggers, static_cast<uint64_t>(kTriggers));
  EXPECT_EQ(st.delivered, static_cast<uint64_t>(kTriggers));
  EXPECT_EQ(st.failed(), 0u);
}

TEST_F(AravisFake, PacketLossGivesFailedCapturesNeverBadData) {
  fake_->set_loss(0.02);  // ~94 packets per 2048x64 capture: most captures lose one
  auto cam = open();
  ASSERT_TRUE(cam);
  ASSERT_TRUE(cam->configure(config(2048, 64, LinePixelFormat::kMono8)));
  ASSERT_TRUE(cam->start());
  int good = 0, failed = 0, absent = 0;
  for (int i = 0; i < 30; ++i) {
    ASSERT_TRUE(cam->trigger());
    auto c = cam->next_capture(milliseconds(2000));
    if (!c) {
      ++absent;  // everything of that frame lost: no buffer at all
      continue;
    }
    if (c->ok()) {
      ++good;
      EXPECT_TRUE(is_profile(c->image, 2048, 64, false)) << "a capture reported good carries wrong data";
    } else {
      ++failed;
      EXPECT_TRUE(c->image.empty());
      EXPECT_FALSE(c->detail.empty());
    }
  }
  std::this_thread::sleep_for(milliseconds(500));
  while (auto late = cam->next_capture(milliseconds(0))) (late->ok() ? good : failed)++;
  EXPECT_GT(failed, 0) << "2% packet loss should fail some captures";
  const CaptureStats st = cam->stats();
  EXPECT_EQ(st.delivered, static_cast<uint64_t>(good));
  EXPECT_EQ(st.failed(), static_cast<uint64_t>(failed));
  EXPECT_GT(st.missing_packets + st.timeouts, 0u);
  RecordProperty("good", good);
  RecordProperty("failed", failed);
  RecordProperty("absent", absent);
}

// The receive settings reach the stream and the transport's counters come back: the stream
// thread and the receive thread run realtime (read back from the kernel) where the process may,
// else say that realtime was refused; the socket buffer asked for is reported with the kernel's cap.
TEST_F(AravisFake, ReceiveSettingsApplyAndTransportCountersAreReported) {
  auto cam = open();
  ASSERT_TRUE(cam);
  LineScanConfig c = config(2048, 16, LinePixelFormat::kMono8, TriggerSource::kFreeRunning);
  c.frame_rate_hz = 200.0;
  c.stream_thread_priority = 5;
  c.packet_resend = false;
  c.socket_buffer_bytes = 1 << 20;
  ASSERT_TRUE(cam->configure(c));
  ASSERT_TRUE(cam->start());
  int good = 0;
  for (int i = 0; i < 10; ++i) {
    auto got = cam->next_capture(milliseconds(2000));
    ASSERT_TRUE(got) << got.error().message;
    good += got->ok() ? 1 : 0;
  }
  ASSERT_TRUE(cam->stop());
  const TransportStats t = cam->transport_stats();
  EXPECT_GE(t.completed_buffers, 10u);
  EXPECT_GE(t.completed_buffers - t.failures, static_cast<uint64_t>(good));
  EXPECT_GT(t.received_packets, 10u * 2048u * 16u / 1500u);  // at least the payload's packets
  EXPECT_TRUE(t.stream_thread == "SCHED_RR 5" || t.stream_thread.find("realtime refused") != std::string::npos) << t.stream_thread;
  EXPECT_TRUE(t.receive_thread == "SCHED_RR 4" || t.receive_thread.find("realtime refused") != std::string::npos) << t.receive_thread;
  EXPECT_EQ(t.socket_buffer_requested, 1 << 20);
  EXPECT_GT(t.socket_buffer_limit, 0);
  EXPECT_TRUE(t.receive_path == "AF_PACKET ring" || t.receive_path == "UDP socket") << t.receive_path;
  // Without the packet socket the driver reads the UDP socket (the fixed buffer applies there).
  c.packet_socket = false;
  ASSERT_TRUE(cam->configure(c));
  ASSERT_TRUE(cam->start());
  for (int i = 0; i < 5; ++i) {
    auto got = cam->next_capture(milliseconds(2000));
    ASSERT_TRUE(got) << got.error().message;
  }
  ASSERT_TRUE(cam->stop());
  EXPECT_EQ(cam->transport_stats().receive_path, "UDP socket");
  EXPECT_GE(cam->transport_stats().completed_buffers, 5u);
  EXPECT_TRUE(cam->close());
}

TEST_F(AravisFake, StoppingTheCameraMidStreamIsControlLost) {
  auto cam = open();
  ASSERT_TRUE(cam);
  LineScanConfig c = config(2048, 16, LinePixelFormat::kMono8, TriggerSource::kFreeRunning);
  c.frame_rate_hz = 100.0;
  ASSERT_TRUE(cam->configure(c));
  ASSERT_TRUE(cam->start());
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(cam->next_capture(milliseconds(2000)));
  const auto stopped = std::chrono::steady_clock::now();
  fake_->stop();
  // Drain what was in flight, then expect the loss to be reported.
  Expected<Capture> got = Capture{};
  do {
    got = cam->next_capture(milliseconds(500));
  } while ((got || got.error().code == ErrorCode::kTimeout) &&
           std::chrono::steady_clock::now() - stopped < std::chrono::seconds(20));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - stopped).count();
  ASSERT_FALSE(got);
  EXPECT_EQ(got.error().code, ErrorCode::kUnavailable);
  EXPECT_NE(got.error().message.find("control lost"), std::string::npos) << got.error().message;
  EXPECT_NE(got.error().message.find("aravis 127.0.0.1"), std::string::npos) << got.error().message;
  // The backend's watchdog (1 s without buffers, then one GVCP read with Aravis's retries);
  // a generous bound, as CI machines are loaded.
  EXPECT_LT(seconds, 10.0);
  std::printf("control lost detected %.2f s after the camera stopped\n", seconds);
  RecordProperty("control_lost_after_s", std::to_string(seconds));
  ASSERT_TRUE(cam->control_lost().has_value());
  EXPECT_FALSE(cam->trigger());  // refused once control is lost
  EXPECT_TRUE(cam->close());
}

TEST_F(AravisFake, RefusedFeaturesNameTheDeviceAndSetting) {
  auto cam = open();
  ASSERT_TRUE(cam);
  Status mono12 = cam->configure(config(2048, 1, LinePixelFormat::kMono12));
  ASSERT_FALSE(mono12);
  EXPECT_NE(mono12.error().message.find("line_camera (aravis 127.0.0.1)"), std::string::npos) << mono12.error().message;
  EXPECT_NE(mono12.error().message.find("pixel_format"), std::string::npos) << mono12.error().message;
  LineScanConfig rate = config(2048, 1, LinePixelFormat::kMono8);
  rate.line_rate_hz = 10000.0;
  Status no_line_rate = cam->configure(rate);
  ASSERT_FALSE(no_line_rate);
  EXPECT_NE(no_line_rate.error().message.find("AcquisitionLineRate"), std::string::npos) << no_line_rate.error().message;
  Status too_wide = cam->configure(config(4096, 1, LinePixelFormat::kMono8));
  ASSERT_FALSE(too_wide);
  EXPECT_NE(too_wide.error().message.find("'width'"), std::string::npos) << too_wide.error().message;
  EXPECT_EQ(cam->state(), DeviceState::kOpen);  // a refused configuration leaves it unconfigured
  // And a good configuration still works after the refusals.
  EXPECT_TRUE(cam->configure(config(2048, 4, LinePixelFormat::kMono8)));
}

// Hardware trigger configuration, as far as the fake goes: its TriggerSource offers Line0 and
// Software (no other lines), and it has no electrical input (tests/acquire/simulated_gige_camera_test.cc
// drives Line0 through the simulated camera). The registers show what the backend set.
TEST_F(AravisFake, HardwareTriggerConfiguresLine0AndRefusesAbsentLines) {
  auto cam = open();
  ASSERT_TRUE(cam);
  ASSERT_TRUE(cam->configure(config(2048, 8, LinePixelFormat::kMono8, TriggerSource::kLine0)));
  ArvFakeCamera* regs = fake_->registers();
  guint32 mode = 0, source = 9;
  ASSERT_TRUE(arv_fake_camera_read_register(regs, ARV_FAKE_CAMERA_REGISTER_TRIGGER_MODE, &mode));
  ASSERT_TRUE(arv_fake_camera_read_register(regs, ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOURCE, &source));
  EXPECT_EQ(mode, 1u) << "TriggerMode=On";
  EXPECT_EQ(source, 0u) << "TriggerSource=Line0";
  ASSERT_TRUE(cam->start());
  EXPECT_FALSE(cam->next_capture(milliseconds(300))) << "no frame without a pulse on Line0";
  ASSERT_TRUE(cam->stop());
  Status line1 = cam->configure(config(2048, 8, LinePixelFormat::kMono8, TriggerSource::kLine1));
  ASSERT_FALSE(line1);
  EXPECT_NE(line1.error().message.find("line_camera (aravis 127.0.0.1)"), std::string::npos) << line1.error().message;
  EXPECT_NE(line1.error().message.find("'trigger'"), std::string::npos) << line1.error().message;
  EXPECT_NE(line1.error().message.find("TriggerSource=Line1"), std::string::npos) << line1.error().message;
  // Mono12Packed is not in the built-in fake's PixelFormat either.
  Status packed = cam->configure(config(2048, 8, LinePixelFormat::kMono12Packed));
  ASSERT_FALSE(packed);
  EXPECT_NE(packed.error().message.find("PixelFormat=Mono12Packed"), std::string::npos) << packed.error().message;
  // An encoder on Line0 triggering each line: the built-in fake's TriggerSelector has only
  // FrameStart and AcquisitionStart.
  LineScanConfig encoder = config(2048, 8, LinePixelFormat::kMono8, TriggerSource::kLine0);
  encoder.trigger_selector = TriggerSelector::kLineStart;
  Status line_start = cam->configure(encoder);
  ASSERT_FALSE(line_start);
  EXPECT_NE(line_start.error().message.find("'trigger_selector'"), std::string::npos) << line_start.error().message;
  EXPECT_NE(line_start.error().message.find("TriggerSelector=LineStart"), std::string::npos) << line_start.error().message;
  encoder.encoder_divider = 4;
  Status divided = cam->configure(encoder);
  ASSERT_FALSE(divided);
  EXPECT_NE(divided.error().message.find("'encoder_divider'"), std::string::npos) << divided.error().message;
}

TEST_F(AravisFake, MissingDeviceNamesTheAddress) {
  auto c = make_line_scan_camera(testing::spec("line_camera", "aravis", {{"address", "127.0.0.2"}}));
  ASSERT_TRUE(c);
  Status s = (*c)->open();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("aravis 127.0.0.2"), std::string::npos) << s.error().message;
  auto neither = make_line_scan_camera(testing::spec("line_camera", "aravis", {}));
  ASSERT_FALSE(neither);
  EXPECT_NE(neither.error().message.find("address"), std::string::npos);
}

TEST_F(AravisFake, OpensByDeviceIdInsideTheNamespace) {
  auto cam = open({{"id", "Aravis-Fake-LSCAL01"}});
  ASSERT_TRUE(cam);
  EXPECT_EQ(cam->state(), DeviceState::kOpen);
}

}  // namespace
}  // namespace lscal::acquire

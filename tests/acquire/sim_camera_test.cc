// Simulated and replay cameras behind the device interfaces: one buffer per trigger, the
// rendered image of the operator's current pose, failed buffers counted and never passed on.
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <future>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "lscal/acquire/replay.h"
#include "rig_fixture.h"

namespace lscal::acquire {
namespace {

using std::chrono::milliseconds;
using testing::CodedRenderer;
using testing::SimRig;

TEST(SimulatedLineScanCamera, OneRenderedCapturePerSoftwareTrigger) {
  SimRig rig;
  auto cam = rig.line_camera();
  ASSERT_TRUE(cam->open());
  ASSERT_TRUE(cam->configure(SimRig::line_config(TriggerSource::kSoftware, 8)));
  ASSERT_TRUE(cam->start());
  // Nothing arrives untriggered.
  EXPECT_FALSE(cam->next_capture(milliseconds(50)));
  for (int i = 1; i <= 20; ++i) {
    if (i == 11) {
      ASSERT_TRUE(rig.context.scene_operator->advance());
    }
    ASSERT_TRUE(cam->trigger());
    auto c = cam->next_capture(milliseconds(2000));
    ASSERT_TRUE(c) << c.error().message;
    ASSERT_TRUE(c->ok());
    EXPECT_EQ(c->sequence, static_cast<uint64_t>(i));
    EXPECT_EQ(c->trigger_sequence, static_cast<uint64_t>(i));
    EXPECT_TRUE(testing::is_line_profile(c->image, i <= 10 ? 500 : 510, 8));
  }
  EXPECT_FALSE(cam->next_capture(milliseconds(50)));  // no extra buffers
  const CaptureStats st = cam->stats();
  EXPECT_EQ(st.triggers, 20u);
  EXPECT_EQ(st.delivered, 20u);
  EXPECT_EQ(st.failed(), 0u);
  ASSERT_TRUE(cam->close());
}

TEST(SimulatedLineScanCamera, HardwareTriggerFromTheTriggerOutput) {
  SimRig rig;
  auto cam = rig.line_camera();
  auto trig = rig.trigger_output();
  ASSERT_TRUE(trig->open());
  ASSERT_TRUE(cam->open());
  ASSERT_TRUE(cam->configure(SimRig::line_config(TriggerSource::kLine0)));
  ASSERT_TRUE(cam->start());
  for (int i = 1; i <= 5; ++i) {
    auto p = trig->pulse();
    ASSERT_TRUE(p);
    EXPECT_EQ(p->sequence, static_cast<uint64_t>(i));
    auto c = cam->next_capture(milliseconds(2000));
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_EQ(c->trigger_sequence, p->sequence);
    EXPECT_GE(c->host_timestamp_ns, p->rising_edge_ns);
  }
  // The pulses were 200 us wide.
  const auto edges = rig.context.gpio->line("trigger")->edges();
  ASSERT_EQ(edges.size(), 10u);
  for (size_t i = 0; i < edges.size(); i += 2) {
    ASSERT_TRUE(edges[i].level);
    ASSERT_FALSE(edges[i + 1].level);
    EXPECT_GE(edges[i + 1].timestamp_ns - edges[i].timestamp_ns, 200000);
  }
}

TEST(SimulatedLineScanCamera, FailedAndMismatchedBuffersAreCountedNotDelivered) {
  SimRig rig;
  auto cam = rig.line_camera({{"fail_triggers", "2,4"}});
  ASSERT_TRUE(cam->open());
  // Configured wider than the renderer draws: every buffer is a size mismatch.
  LineScanConfig wrong = SimRig::line_config(TriggerSource::kSoftware);
  wrong.width = SimRig::kLineWidth + 1;
  ASSERT_TRUE(cam->configure(wrong));
  ASSERT_TRUE(cam->start());
  ASSERT_TRUE(cam->trigger());
  auto c = cam->next_capture(milliseconds(2000));
  ASSERT_TRUE(c);
  EXPECT_EQ(c->status, CaptureStatus::kSizeMismatch);
  EXPECT_TRUE(c->image.empty());
  ASSERT_TRUE(cam->stop());
  ASSERT_TRUE(cam->configure(SimRig::line_config(TriggerSource::kSoftware)));
  ASSERT_TRUE(cam->start());  // trigger numbering restarts with streaming
  int good = 0, failed = 0;
  for (int i = 1; i <= 5; ++i) {
    ASSERT_TRUE(cam->trigger());
    auto got = cam->next_capture(milliseconds(2000));
    ASSERT_TRUE(got);
    if (got->ok()) {
      ++good;
      EXPECT_FALSE(got->image.empty());
    } else {
      ++failed;
      EXPECT_EQ(got->status, CaptureStatus::kMissingPackets);
      EXPECT_TRUE(got->image.empty());
      EXPECT_TRUE(got->trigger_sequence == 2u || got->trigger_sequence == 4u);
    }
  }
  EXPECT_EQ(good, 3);
  EXPECT_EQ(failed, 2);
  const CaptureStats st = cam->stats();
  EXPECT_EQ(st.delivered, 3u);
  EXPECT_EQ(st.missing_packets, 2u);
  EXPECT_EQ(st.size_mismatches, 1u);
}

TEST(SimulatedLineScanCamera, Mono16ScalesTheRenderedProfile) {
  SimRig rig;
  auto cam = rig.line_camera();
  ASSERT_TRUE(cam->open());
  LineScanConfig c16 = SimRig::line_config(TriggerSource::kSoftware, 1);
  c16.pixel_format = LinePixelFormat::kMono16;
  ASSERT_TRUE(cam->configure(c16));
  ASSERT_TRUE(cam->start());
  ASSERT_TRUE(cam->trigger());
  auto c = cam->next_capture(milliseconds(2000));
  ASSERT_TRUE(c && c->ok());
  ASSERT_EQ(c->image.type(), CV_16UC1);
  for (int v = 0; v < c->image.cols; ++v)
    ASSERT_EQ(c->image.at<uint16_t>(0, v), 257 * CodedRenderer::line_pixel(500, v));
}

TEST(SimulatedLineScanCamera, QueueOverflowIsCounted) {
  SimRig rig;
  auto cam = rig.line_camera({{"latency_ms", "0"}});
  ASSERT_TRUE(cam->open());
  ASSERT_TRUE(cam->configure(SimRig::line_config(TriggerSource::kSoftware, 1)));
  ASSERT_TRUE(cam->start());
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(cam->trigger());  // queue holds 64
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (cam->stats().delivered + cam->stats().overflowed < 100 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(milliseconds(5));
  const CaptureStats st = cam->stats();
  EXPECT_EQ(st.delivered, 100u);
  EXPECT_EQ(st.overflowed, 36u);
  EXPECT_EQ(cam->discard_pending(), 64u);
  // The next capture queued says how many the queue dropped just before it (a scan reports
  // those lines as "queue full", not as lost by the camera).
  ASSERT_TRUE(cam->trigger());
  auto next = cam->next_capture(milliseconds(2000));
  ASSERT_TRUE(next) << next.error().message;
  EXPECT_EQ(next->overflowed_before, 36u);
  ASSERT_TRUE(cam->trigger());
  auto after = cam->next_capture(milliseconds(2000));
  ASSERT_TRUE(after) << after.error().message;
  EXPECT_EQ(after->overflowed_before, 0u);
}

TEST(SimulatedFrameCamera, FreeRunningAtTheConfiguredRate) {
  SimRig rig;
  auto cam = rig.frame_camera();
  ASSERT_TRUE(cam->open());
  ASSERT_TRUE(cam->configure(SimRig::frame_config(false, 100.0)));
  ASSERT_TRUE(cam->start());
  int64_t last_ts = 0;
  uint64_t last_seq = 0;
  for (int i = 0; i < 10; ++i) {
    auto c = cam->next_capture(milliseconds(2000));
    ASSERT_TRUE(c && c->ok());
    EXPECT_FALSE(c->trigger_sequence.has_value());
    EXPECT_GT(c->sequence, last_seq);
    EXPECT_GT(c->host_timestamp_ns, last_ts);
    EXPECT_EQ(c->image.at<uint8_t>(5, 7), CodedRenderer::frame_pixel(500, 5, 7));
    last_seq = c->sequence;
    last_ts = c->host_timestamp_ns;
  }
}

// A coded renderer whose frames wait for the test's go-ahead: a render as slow as the test wants.
class GatedRenderer : public CodedRenderer {
 public:
  GatedRenderer() : CodedRenderer(SimRig::kLineWidth, SimRig::kFrameWidth, SimRig::kFrameHeight) {}
  Expected<cv::Mat> render_frame(const Rigid3d& pose) override {
    {
      std::unique_lock lock(mutex_);
      started_ = true;
      changed_.notify_all();
      changed_.wait(lock, [this] { return released_; });
    }
    return CodedRenderer::render_frame(pose);
  }
  void wait_started() {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [this] { return started_; });
  }
  void release() {
    std::lock_guard lock(mutex_);
    released_ = true;
    changed_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  bool started_ = false, released_ = false;
};

// The simulator's rendering is the host's cost, not the camera's latency: a buffer whose trigger
// came is waited for past the timeout however slowly it renders (a loaded machine), while a
// dropped trigger and one whose buffer is due later than the timeout (late_triggers) still time
// out at the timeout.
TEST(SimulatedFrameCamera, RenderingSlowerThanTheTimeoutIsNotALateBuffer) {
  SimRig rig;
  auto gated = std::make_shared<GatedRenderer>();
  rig.context.renderer = gated;
  auto cam = rig.frame_camera({{"drop_triggers", "1"}, {"late_triggers", "2"}, {"late_ms", "60000"}});
  auto trig = rig.trigger_output();
  ASSERT_TRUE(trig->open());
  ASSERT_TRUE(cam->open());
  ASSERT_TRUE(cam->configure(SimRig::frame_config(true)));
  ASSERT_TRUE(cam->start());

  ASSERT_TRUE(trig->pulse());  // dropped: nothing is owed
  auto missing = cam->next_capture(milliseconds(20));
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kTimeout);
  ASSERT_TRUE(trig->pulse());  // due in a minute: late, whatever the host's speed
  auto late = cam->next_capture(milliseconds(20));
  ASSERT_FALSE(late);
  EXPECT_EQ(late.error().code, ErrorCode::kTimeout);

  ASSERT_TRUE(trig->pulse());  // due now, rendering until released
  gated->wait_started();
  auto taken = std::async(std::launch::async, [&] { return cam->next_capture(milliseconds(20)); });
  EXPECT_EQ(taken.wait_for(milliseconds(200)), std::future_status::timeout) << "gave up on a buffer being rendered";
  gated->release();
  auto c = taken.get();
  ASSERT_TRUE(c) << c.error().message;
  ASSERT_TRUE(c->ok());
  EXPECT_EQ(c->trigger_sequence, 3u);
  EXPECT_EQ(c->image.at<uint8_t>(5, 7), CodedRenderer::frame_pixel(500, 5, 7));
  ASSERT_TRUE(cam->stop());  // discards the late job
}

TEST(SimulatedFrameCamera, ExternalTriggerNeedsTheRigGpio) {
  SimRig rig;
  rig.context.gpio.reset();
  auto cam = rig.frame_camera();
  ASSERT_TRUE(cam->open());
  Status s = cam->configure(SimRig::frame_config(true));
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("frame_camera (simulated)"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("external_trigger"), std::string::npos) << s.error().message;
}

TEST(ReplayCameras, ReplayTheRecordedImagesInOrder) {
  const auto dir = std::filesystem::temp_directory_path() / ("lscal_replay_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::vector<ReplayEntry> entries;
  for (int k = 1; k <= 3; ++k) {
    cv::Mat line(4, SimRig::kLineWidth, CV_8UC1, cv::Scalar(10 * k));
    cv::Mat frame(SimRig::kFrameHeight, SimRig::kFrameWidth, CV_8UC1, cv::Scalar(20 * k));
    ReplayEntry e;
    e.line_image = dir / ("line" + std::to_string(k) + ".png");
    e.frame_image = dir / ("frame" + std::to_string(k) + ".png");
    ASSERT_TRUE(cv::imwrite(e.line_image.string(), line));
    ASSERT_TRUE(cv::imwrite(e.frame_image.string(), frame));
    entries.push_back(e);
  }
  SimRig rig;
  rig.context.replay = std::make_shared<ReplaySource>(entries);
  ASSERT_TRUE(rig.context.replay->check());
  auto line = make_line_scan_camera(testing::spec("line_camera", "replay"), rig.context);
  auto frame = make_frame_camera(testing::spec("frame_camera", "replay"), rig.context);
  ASSERT_TRUE(line && frame);
  auto trig = rig.trigger_output();
  ASSERT_TRUE(trig->open());
  ASSERT_TRUE((*line)->open() && (*frame)->open());
  ASSERT_TRUE((*line)->configure(SimRig::line_config(TriggerSource::kLine0)));
  ASSERT_TRUE((*frame)->configure(SimRig::frame_config(true)));
  ASSERT_TRUE((*line)->start() && (*frame)->start());
  for (int k = 1; k <= 4; ++k) {
    ASSERT_TRUE(trig->pulse());
    auto l = (*line)->next_capture(milliseconds(2000));
    auto f = (*frame)->next_capture(milliseconds(2000));
    ASSERT_TRUE(l && f);
    if (k <= 3) {
      ASSERT_TRUE(l->ok() && f->ok());
      EXPECT_EQ(l->image.at<uint8_t>(2, 100), 10 * k);
      EXPECT_EQ(f->image.at<uint8_t>(3, 4), 20 * k);
    } else {  // past the end of the session: a failed buffer that says why
      EXPECT_FALSE(l->ok());
      EXPECT_NE(l->detail.find("no entry for trigger 4"), std::string::npos) << l->detail;
    }
  }
  std::filesystem::remove(entries[1].frame_image);
  Status missing = rig.context.replay->check();
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("entry 2"), std::string::npos) << missing.error().message;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace lscal::acquire

// Replay of the recorded sessions in tests/data/sessions through the factory's replay cameras and
// stereo capture: each pair is the journal's pose, with its images byte for byte and its recorded
// trigger sequence, buffer timestamps and trigger-to-buffer intervals (8- and 16-bit captures).
#include <gtest/gtest.h>

#include "lscal/acquire/factory.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/replay.h"
#include "lscal/acquire/stereo_capture.h"
#include "lscal/calib/session/session.h"
#include "rig_fixture.h"

namespace lscal::acquire {
namespace {

const std::filesystem::path kSessions = std::filesystem::path(LSCAL_SOURCE_DIR) / "tests/data/sessions";

using testing::identical;

void replay_session(const std::string& name, const char* line_format, const char* frame_format) {
  SCOPED_TRACE(name);
  auto session = load_session(kSessions / name);
  ASSERT_TRUE(session) << session.error().message;
  ASSERT_FALSE(session->poses.empty());
  auto replay = ReplaySource::load_session(kSessions / name);
  ASSERT_TRUE(replay) << replay.error().message;
  ASSERT_EQ((*replay)->size(), session->poses.size());

  BackendContext ctx;
  ctx.replay = *replay;
  ctx.gpio = std::make_shared<InMemoryGpioChip>();
  const CaptureSettings& cs = session->manifest.capture;
  const BackendSpec line_spec = testing::spec(
      "line_camera", "replay",
      {{"width", std::to_string(cs.line_width_px)}, {"lines_per_capture", std::to_string(cs.lines_per_capture)},
       {"pixel_format", line_format}, {"trigger", "Line0"}});
  const BackendSpec frame_spec = testing::spec(
      "frame_camera", "replay",
      {{"width", std::to_string(cs.frame_width_px)}, {"height", std::to_string(cs.frame_height_px)},
       {"pixel_format", frame_format}, {"external_trigger", "true"}});
  auto line = make_line_scan_camera(line_spec, ctx);
  auto frame = make_frame_camera(frame_spec, ctx);
  auto trigger = make_trigger_output(testing::spec("trigger", "in_memory"), ctx);
  ASSERT_TRUE(line && frame && trigger);
  auto lc = LineScanConfig::from_settings(line_spec.settings);
  auto fc = FrameCameraConfig::from_settings(frame_spec.settings);
  ASSERT_TRUE(lc && fc) << (lc ? fc.error().message : lc.error().message);
  ASSERT_TRUE((*trigger)->open());
  ASSERT_TRUE((*line)->open() && (*line)->configure(*lc) && (*line)->start());
  ASSERT_TRUE((*frame)->open() && (*frame)->configure(*fc) && (*frame)->start());
  StereoCapture stereo(**line, **frame, trigger->get(), {});

  for (const PoseRecord& pose : session->poses) {
    SCOPED_TRACE(pose.id);
    auto pair = stereo.capture();
    ASSERT_TRUE(pair) << pair.error().message;
    auto want_line = read_pose_image(*session, pose, PoseImage::kLine);
    auto want_frame = read_pose_image(*session, pose, PoseImage::kFrame);
    ASSERT_TRUE(want_line && want_frame);
    EXPECT_TRUE(identical(pair->line.image, *want_line));
    EXPECT_TRUE(identical(pair->frame.image, *want_frame));
    EXPECT_EQ(pair->line.image.depth(), cs.bit_depth == 16 ? CV_16U : CV_8U);
    // The recorded numbering and timing, not the live ones.
    EXPECT_EQ(pair->line.sequence, pose.trigger_sequence);
    EXPECT_EQ(pair->frame.sequence, pose.trigger_sequence);
    EXPECT_EQ(pair->line.device_timestamp_ns, pose.line_buffer_ns);
    EXPECT_EQ(pair->frame.device_timestamp_ns, pose.frame_buffer_ns);
    // The replay cameras time from the edge they see on the in-memory trigger line, stamped a
    // moment (~1 us; more on a loaded machine) after StereoCapture stamps the pulse.
    constexpr int64_t kEdgeDelayBoundNs = 5000000;
    EXPECT_GE(pair->line_latency_ns, pose.line_buffer_ns - pose.trigger_ns);
    EXPECT_LT(pair->line_latency_ns, pose.line_buffer_ns - pose.trigger_ns + kEdgeDelayBoundNs);
    EXPECT_GE(pair->frame_skew_ns, pose.frame_buffer_ns - pose.trigger_ns);
    EXPECT_LT(pair->frame_skew_ns, pose.frame_buffer_ns - pose.trigger_ns + kEdgeDelayBoundNs);
    EXPECT_EQ(pair->frame.host_timestamp_ns - pair->line.host_timestamp_ns, pose.frame_buffer_ns - pose.line_buffer_ns)
        << "the line-to-frame interval is exactly the recorded one";
    auto entry = (*replay)->entry(pair->trigger_sequence);
    ASSERT_TRUE(entry);
    EXPECT_EQ(entry->pose_id, pose.id);
    EXPECT_EQ(entry->trigger_ns, pose.trigger_ns);
    EXPECT_EQ(entry->sync_skew_us, pose.sync_skew_us);
  }
  auto past_end = stereo.capture();
  EXPECT_FALSE(past_end) << "a session has no pose beyond its journal";
}

TEST(ReplaySession, EightBitSessionReplaysItsPosesAndTiming) { replay_session("tilts-8bit", "Mono8", "GREY"); }
TEST(ReplaySession, SixteenBitSessionReplaysItsPosesAndTiming) { replay_session("depths-16bit", "Mono16", "GREY"); }

TEST(ReplaySession, MissingSessionNamesTheFile) {
  auto replay = ReplaySource::load_session(kSessions / "no-such-session");
  ASSERT_FALSE(replay);
  EXPECT_NE(replay.error().message.find("no-such-session"), std::string::npos) << replay.error().message;
}

}  // namespace
}  // namespace lscal::acquire

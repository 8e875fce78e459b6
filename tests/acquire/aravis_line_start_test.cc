// The Aravis backend's encoder configuration (TriggerSelector=LineStart on Line1, TriggerDivider)
// against the simulated GigE camera: Aravis's fake GigE Vision camera served with lscal's GenICam
// file (acquire/genicam/lscal-fake-line-scan.xml, the simulated camera's default: FrameStart and
// LineStart each with its own mode, source and divider), in-process over loopback in the private
// network namespace of netns_main.cc.
//
// What this shows, and what it cannot: the backend's LineStart configuration is resolved through a
// GenICam file and written over GVCP, and the fake's registers hold it (read back here); a scan then
// streams over GVSP through record_scan with one line per TriggerDivider encoder edges on Line1,
// while the frame trigger pulses Line0. Aravis's fake sends whole frames only and has no input
// line: the inputs and the per-line exposure are lscal's simulated GigE camera
// (simulated_gige_camera.cc), which takes the rising edges of the in-memory "encoder" line (Line1)
// as lines while LineStart is On with source Line1 and sends a frame through the fake's software
// trigger once Height lines are in, each line rendered at its edge's time. So the test proves the
// configuration path and the streaming of an encoder-paced scan, not a camera's own line timing.
#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>

#include "lscal/acquire/factory.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/scan_recorder.h"
#include "lscal/acquire/simulated_gige_camera.h"
#include "lscal/calib/session/scan_writer.h"
#include "support/netns.h"
#include "rig_fixture.h"

namespace lscal::acquire {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 64;
constexpr int kLines = 8;  // per buffer

// The fake's registers (acquire/genicam/lscal-fake-line-scan.xml): TriggerMode one bit per trigger
// (FrameStart 1, LineStart 2), each trigger's source, activation and divider 0x20 x selector apart.
constexpr uint32_t kRegWidth = 0x100, kRegHeight = 0x104, kRegTriggerModes = 0x300, kRegTriggerSelector = 0x310,
                   kRegFrameStartSource = 0x304, kRegLineStartSource = 0x344, kRegLineStartActivation = 0x348,
                   kRegLineStartDivider = 0x354;

// Every line carries the time it was exposed at (its first 8 pixels, little endian), frames are black.
class EdgeTimeRenderer final : public SceneRenderer {
 public:
  Expected<cv::Mat> render_line(const Rigid3d&, int lines) override { return cv::Mat(lines, kWidth, CV_8UC1, cv::Scalar(0)); }
  Expected<cv::Mat> render_frame(const Rigid3d&) override { return cv::Mat(48, 64, CV_8UC1, cv::Scalar(0)); }
  std::optional<Expected<cv::Mat>> lines_at(const std::vector<int64_t>& exposure_ns) override {
    cv::Mat out(static_cast<int>(exposure_ns.size()), kWidth, CV_8UC1, cv::Scalar(0));
    for (int r = 0; r < out.rows; ++r) std::memcpy(out.ptr(r), &exposure_ns[r], sizeof(int64_t));
    return Expected<cv::Mat>(std::move(out));
  }
  static int64_t time_of(const cv::Mat& row) {
    int64_t t = 0;
    std::memcpy(&t, row.ptr(), sizeof t);
    return t;
  }
};

class AravisLineStart : public ::testing::Test {
 protected:
  void SetUp() override {
    LSCAL_REQUIRE_NETNS();
    ctx_.renderer = std::make_shared<EdgeTimeRenderer>();
    ctx_.scene_operator = std::make_shared<SimulatedOperator>(std::vector<Rigid3d>{Rigid3d()});
    ctx_.gpio = std::make_shared<InMemoryGpioChip>();
    auto line = make_line_scan_camera(testing::spec("line_camera", "aravis",
                                                    {{"simulated_camera", "true"}, {"encoder_line", "encoder"},
                                                     {"watchdog_ms", "500"}}),
                                      ctx_);
    ASSERT_TRUE(line) << line.error().message;
    line_ = std::move(*line);
    ASSERT_TRUE(ctx_.simulated && ctx_.simulated->line_camera);
    sim_ = ctx_.simulated->line_camera;
    ASSERT_TRUE(line_->open());
  }

  static LineScanConfig encoder_config(TriggerSource line = TriggerSource::kLine1, int divider = 2) {
    LineScanConfig c;
    c.width = kWidth;
    c.lines_per_capture = kLines;
    c.trigger = line;
    c.trigger_selector = TriggerSelector::kLineStart;
    c.encoder_divider = divider;
    c.encoder_um_per_tick = 100;
    return c;
  }
  uint32_t reg(uint32_t address) const {
    auto v = sim_->read_register(address);
    EXPECT_TRUE(v.has_value()) << std::hex << address;
    return v ? *v : 0xffffffffu;
  }

  BackendContext ctx_;
  std::unique_ptr<LineScanCameraDevice> line_;
  std::shared_ptr<SimulatedGigeCamera> sim_;
};

TEST_F(AravisLineStart, TheBackendsEncoderConfigurationIsTakenAndReadBack) {
  Status s = line_->configure(encoder_config());
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(reg(kRegTriggerSelector), 2u) << "TriggerSelector=LineStart";
  EXPECT_EQ(reg(kRegTriggerModes), 2u) << "LineStart TriggerMode=On, FrameStart Off";
  EXPECT_EQ(reg(kRegLineStartSource), 2u) << "LineStart TriggerSource=Line1";
  EXPECT_EQ(reg(kRegLineStartActivation), 0u) << "TriggerActivation=RisingEdge";
  EXPECT_EQ(reg(kRegLineStartDivider), 2u) << "LineStart TriggerDivider=2";
  EXPECT_EQ(reg(kRegWidth), static_cast<uint32_t>(kWidth));
  EXPECT_EQ(reg(kRegHeight), static_cast<uint32_t>(kLines));
  // Line2 is declared (value 3) though nothing is wired to it; divider 1 is written too.
  ASSERT_TRUE(line_->configure(encoder_config(TriggerSource::kLine2, 1)));
  EXPECT_EQ(reg(kRegLineStartSource), 3u) << "TriggerSource=Line2";
  EXPECT_EQ(reg(kRegLineStartDivider), 1u);
  // Back to a software-triggered capture: FrameStart On (the fake's own trigger), LineStart Off.
  LineScanConfig capture = encoder_config();
  capture.trigger_selector = TriggerSelector::kFrameStart;
  capture.trigger = TriggerSource::kSoftware;
  ASSERT_TRUE(line_->configure(capture));
  EXPECT_EQ(reg(kRegTriggerSelector), 0u) << "TriggerSelector=FrameStart";
  EXPECT_EQ(reg(kRegTriggerModes), 1u) << "FrameStart TriggerMode=On, LineStart Off";
  EXPECT_EQ(reg(kRegFrameStartSource), 1u) << "TriggerSource=Software";
  ASSERT_TRUE(line_->start());
  ASSERT_TRUE(line_->trigger());
  auto one = line_->next_capture(std::chrono::milliseconds(5000));
  ASSERT_TRUE(one) << one.error().message;
  EXPECT_TRUE(one->ok()) << one->detail;
  ASSERT_TRUE(line_->stop());
}

// A 400-line encoder scan through record_scan, a line every 2 encoder pulses: the encoder (a thread
// toggling the in-memory "encoder" line, Line1, at about 2 kHz once the camera streams) drives the
// lines; the i-th scan line is the line exposed at rising edge 2i (the first, then every second),
// none lost; the frames (every 100 lines, pulsed on the in-memory "trigger" line, which is also the
// camera's Line0) at their lines, those pulses not taken as lines.
TEST_F(AravisLineStart, AnEncoderScanOnLine1StreamsALineEverySecondEdge) {
  const LineScanConfig lc = encoder_config();
  ASSERT_TRUE(line_->configure(lc));
  auto frame = make_frame_camera(testing::spec("frame_camera", "simulated"), ctx_);
  auto trigger = make_trigger_output(testing::spec("trigger", "in_memory", {{"pulse_width_us", "50"}}), ctx_);
  ASSERT_TRUE(frame && trigger);
  FrameCameraConfig fc;
  fc.width = 64;
  fc.height = 48;
  fc.external_trigger = true;
  ASSERT_TRUE((*frame)->open() && (*frame)->configure(fc) && (*trigger)->open());
  const fs::path dir = fs::path(::testing::TempDir()) / ("lscal_aravis_line_start." + std::to_string(::getpid()));
  fs::remove_all(dir);
  ScanDirectory d;
  d.sensor_pixels = kWidth;
  d.significant_bits = 8;
  auto clock = lc.scan_line_clock();
  ASSERT_TRUE(clock) << clock.error().message;
  d.clock = *clock;
  d.chunk_lines = 128;
  auto writer = ScanWriter::create(dir, d);
  ASSERT_TRUE(writer) << writer.error().message;
  ScanRecordOptions o;
  o.lines = 400;
  o.first_trigger = 50;
  o.trigger_every = 100;
  o.chunk_lines = 128;
  o.ring_chunks = 8;
  std::atomic<bool> done{false};
  std::shared_ptr<InMemoryGpioLine> encoder = ctx_.gpio->line("encoder");
  std::thread motor([&] {
    while (line_->state() != DeviceState::kStreaming && !done) std::this_thread::sleep_for(std::chrono::microseconds(200));
    while (!done) {
      encoder->set_level(true);
      std::this_thread::sleep_for(std::chrono::microseconds(250));
      encoder->set_level(false);
      std::this_thread::sleep_for(std::chrono::microseconds(250));
    }
  });
  auto r = record_scan(*line_, **frame, **trigger, *writer, o);
  done = true;
  motor.join();
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->status, "complete");
  EXPECT_EQ(r->lost_lines(), 0) << ::testing::PrintToString(r->notes);
  EXPECT_EQ(r->frames, 4);
  auto scan = load_scan_directory(dir.string());
  ASSERT_TRUE(scan) << scan.error().message;
  EXPECT_EQ(scan->clock.kind, LineClock::Kind::kEncoder);
  auto image = read_scan_image(*scan);
  ASSERT_TRUE(image) << image.error().message;
  ASSERT_EQ(image->rows, 400);
  std::vector<int64_t> rising;
  for (const GpioEdge& e : encoder->edges())
    if (e.level) rising.push_back(e.timestamp_ns);
  ASSERT_GE(rising.size(), 800u);
  int wrong = 0;
  for (int i = 0; i < image->rows; ++i) wrong += EdgeTimeRenderer::time_of(image->row(i)) != rising[2 * i];
  EXPECT_EQ(wrong, 0) << "lines not exposed at every second encoder edge";
  EXPECT_GE(sim_->lines_exposed(), 400u);
  EXPECT_GE(sim_->line_triggers_ignored(), 4u) << "the frame pulses on Line0 are no trigger of a LineStart on Line1";
  ASSERT_EQ(scan->triggers.size(), 4u);
  for (size_t k = 0; k < scan->triggers.size(); ++k) EXPECT_EQ(scan->triggers[k].line, 50 + 100 * static_cast<int>(k));
  std::printf("encoder scan from the fake: %d lines at %zu encoder edges, %llu frames fired, %d lost\n", image->rows, rising.size(),
              static_cast<unsigned long long>(sim_->line_triggers_fired()), r->lost_lines());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace lscal::acquire

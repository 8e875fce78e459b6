// V4L2 and GPIO backends against the real kernel drivers (vivid, gpio-sim), run inside the
// qemu guest that tests/vm/run_vm_tests.sh boots. The guest's init loads the modules and creates
// the gpio-sim chip (8 lines; line 3 named LSCAL_LED) before it runs this binary; outside that
// guest every test skips.
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include <filesystem>

#include "acquire/line_index_renderer.h"
#include "lscal/acquire/factory.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/scan_recorder.h"
#include "lscal/calib/session/scan_writer.h"
#include "line_sampler.h"

namespace lscal::acquire {
namespace {

using std::chrono::milliseconds;

BackendSpec spec(const std::string& role, const std::string& backend, std::map<std::string, std::string> s) {
  return {role, backend, Settings(role + " (" + backend + ")", std::move(s))};
}

// Where the guest's init put the simulated chip's sysfs lines (env LSCAL_GPIO_SIM_SYSFS).
std::string sim_sysfs() {
  const char* p = std::getenv("LSCAL_GPIO_SIM_SYSFS");
  return p == nullptr ? "" : p;
}

#define REQUIRE_GUEST()                                                                               \
  do {                                                                                                \
    if (std::getenv("LSCAL_VM_GUEST") == nullptr) GTEST_SKIP() << "runs only inside the qemu guest (tests/vm)"; \
  } while (0)

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::string s;
  std::getline(in, s);
  return s;
}

void write_file(const std::string& path, const std::string& value) {
  std::ofstream out(path);
  out << value;
}

// --- V4L2 / vivid -----------------------------------------------------------------------------

TEST(Vivid, NegotiatesFormatsAndStreamsMonotonicFrames) {
  REQUIRE_GUEST();
  for (const char* format : {"GREY", "YUYV"}) {
    SCOPED_TRACE(format);
    auto cam = make_frame_camera(spec("frame_camera", "v4l2", {{"device", "/dev/video0"}}));
    ASSERT_TRUE(cam) << cam.error().message;
    ASSERT_TRUE((*cam)->open());
    FrameCameraConfig c;
    c.width = 640;
    c.height = 480;
    c.pixel_format = *parse_frame_pixel_format(format);
    c.frame_rate_hz = 30;
    Status s = (*cam)->configure(c);
    ASSERT_TRUE(s) << s.error().message;
    EXPECT_EQ((*cam)->negotiated()->width, 640);
    EXPECT_EQ((*cam)->negotiated()->height, 480);
    ASSERT_TRUE((*cam)->start());
    const int frames = std::string(format) == "GREY" ? 120 : 30;
    int64_t last_ts = 0;
    uint64_t last_seq = 0;
    int ok = 0;
    for (int i = 0; i < frames; ++i) {
      auto f = (*cam)->next_capture(milliseconds(5000));
      ASSERT_TRUE(f) << f.error().message;
      ASSERT_TRUE(f->ok()) << f->detail;
      EXPECT_EQ(f->image.rows, 480);
      EXPECT_EQ(f->image.cols, 640);
      EXPECT_EQ(f->image.type(), CV_8UC1);
      if (i > 0) {
        EXPECT_GT(f->host_timestamp_ns, last_ts) << "frame " << i;
        EXPECT_GT(f->sequence, last_seq) << "frame " << i;  // TCG may skip a few, never repeat
      }
      last_ts = f->host_timestamp_ns;
      last_seq = f->sequence;
      ++ok;
    }
    EXPECT_EQ(ok, frames);
    // Timestamps are on the host's monotonic clock (the one pairing uses). vivid computes them
    // from its frame period, so under TCG they may run a few frames ahead of now.
    const int64_t now = monotonic_now_ns();
    EXPECT_LT(std::llabs(last_ts - now), 2'000'000'000LL) << "timestamp " << last_ts << " vs now " << now;
    ASSERT_TRUE((*cam)->close());
  }
}

TEST(Vivid, RefusesWhatTheDriverCannotDo) {
  REQUIRE_GUEST();
  auto missing = make_frame_camera(spec("frame_camera", "v4l2", {{"device", "/dev/video9"}}));
  ASSERT_TRUE(missing);
  Status s = (*missing)->open();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("/dev/video9"), std::string::npos) << s.error().message;
  auto cam = make_frame_camera(spec("frame_camera", "v4l2", {{"device", "/dev/video0"}}));
  ASSERT_TRUE(cam && (*cam)->open());
  FrameCameraConfig trig;
  trig.external_trigger = true;
  Status t = (*cam)->configure(trig);
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("external_trigger"), std::string::npos) << t.error().message;
}

// --- GPIO / gpio-sim --------------------------------------------------------------------------

TEST(GpioSim, TriggerPulsesAreSeenOnTheSimulatedLine) {
  REQUIRE_GUEST();
  constexpr auto kWidth = milliseconds(100);
  auto trig = make_trigger_output(spec("trigger", "gpiod", {{"chip", "gpiochip0"}, {"offset", "0"},
                                                            {"pulse_width_us", std::to_string(kWidth.count() * 1000)}}));
  ASSERT_TRUE(trig) << trig.error().message;
  ASSERT_TRUE((*trig)->open());
  const std::string value = sim_sysfs() + "/sim_gpio0/value";
  ASSERT_EQ(read_file(value), "0");
  constexpr int kPulses = 10;
  int certain = 0;  // pulses the sampler cannot have missed
  {
    lscal::testing::LineSampler sampler(value);
    for (int i = 0; i < kPulses; ++i) {
      sampler.mark();
      ASSERT_TRUE((*trig)->pulse());
      std::this_thread::sleep_for(milliseconds(20));
      if (sampler.saw_every_pulse_of(kWidth)) ++certain;
    }
    // No pulse is seen twice or invented; every one the sampler kept up with is seen.
    EXPECT_LE(sampler.rising(), kPulses);
    EXPECT_GE(sampler.rising(), certain);
    std::printf("trigger pulses: %d seen, %d of %d with the sampler keeping up\n", sampler.rising(), certain, kPulses);
  }
  EXPECT_EQ(read_file(value), "0");
  EXPECT_EQ((*trig)->pulses(), static_cast<uint64_t>(kPulses));
}

TEST(GpioSim, InjectedButtonEdgesArriveOnceEachDebounced) {
  REQUIRE_GUEST();
  auto button = make_button_input(spec("button", "gpiod", {{"chip", "gpiochip0"}, {"offset", "1"}, {"debounce_ms", "30"}}));
  ASSERT_TRUE(button) << button.error().message;
  const std::string pull = sim_sysfs() + "/sim_gpio1/pull";
  write_file(pull, "pull-down");
  ASSERT_TRUE((*button)->open());
  constexpr int kPresses = 5;
  for (int i = 0; i < kPresses; ++i) {
    // A bouncing press: up, down, up within a few ms, then held.
    for (const char* p : {"pull-up", "pull-down", "pull-up"}) write_file(pull, p);
    auto down = (*button)->next_event(milliseconds(3000));
    ASSERT_TRUE(down) << down.error().message;
    EXPECT_TRUE(down->pressed);
    for (const char* p : {"pull-down", "pull-up", "pull-down"}) write_file(pull, p);
    auto up = (*button)->next_event(milliseconds(3000));
    ASSERT_TRUE(up) << up.error().message;
    EXPECT_FALSE(up->pressed);
  }
  EXPECT_FALSE((*button)->next_event(milliseconds(200))) << "more events than presses";
  EXPECT_GE((*button)->raw_edges(), static_cast<uint64_t>(2 * kPresses));
  ASSERT_TRUE((*button)->close());
}

TEST(GpioSim, LedByLineNameAndPatterns) {
  REQUIRE_GUEST();
  auto led = make_status_led(spec("status_led", "gpiod", {{"line", "LSCAL_LED"}}));
  ASSERT_TRUE(led) << led.error().message;
  Status s = (*led)->open();
  ASSERT_TRUE(s) << s.error().message;
  const std::string value = sim_sysfs() + "/sim_gpio3/value";
  ASSERT_TRUE((*led)->set_pattern(LedPattern::kOn));
  std::this_thread::sleep_for(milliseconds(100));
  EXPECT_EQ(read_file(value), "1");
  ASSERT_TRUE((*led)->set_pattern(LedPattern::kOff));
  std::this_thread::sleep_for(milliseconds(100));
  EXPECT_EQ(read_file(value), "0");
  ASSERT_TRUE((*led)->close());
}

TEST(GpioSim, BadLinesNameTheSetting) {
  REQUIRE_GUEST();
  auto far = make_trigger_output(spec("trigger", "gpiod", {{"chip", "gpiochip0"}, {"offset", "40"}}));
  ASSERT_TRUE(far);
  Status s = (*far)->open();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("trigger (gpiod gpiochip0:40)"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("'offset'"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("8 lines"), std::string::npos) << s.error().message;
  auto chip = make_button_input(spec("button", "gpiod", {{"chip", "gpiochip7"}, {"offset", "0"}}));
  ASSERT_TRUE(chip);
  Status c = (*chip)->open();
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("'chip'"), std::string::npos) << c.error().message;
  auto name = make_status_led(spec("status_led", "gpiod", {{"line", "NO_SUCH_LINE"}}));
  ASSERT_TRUE(name);
  Status n = (*name)->open();
  ASSERT_FALSE(n);
  EXPECT_NE(n.error().message.find("NO_SUCH_LINE"), std::string::npos) << n.error().message;
}

// --- A scan against the real stand-ins: vivid streaming, triggers on gpio-sim ------------------
//
// The simulated line camera runs free at 1000 lines/s (every line carries its index:
// LineIndexRenderer); record_scan pulses gpio-sim line 0 every 200 lines, and vivid, which has no
// trigger input, streams at 30 frames/s: each pulse is paired with the frame nearest its rising
// edge (both on CLOCK_MONOTONIC). The pulses are counted on sim_gpio0/value.

TEST(VividGpioSim, ScanPairsVividsStreamWithEveryPulseOnGpioSim) {
  REQUIRE_GUEST();
  const auto started = std::chrono::steady_clock::now();
  BackendContext context;
  context.renderer = std::make_shared<lscal::testing::LineIndexRenderer>(64, 8, 8);
  context.scene_operator = std::make_shared<SimulatedOperator>(std::vector<Rigid3d>{Rigid3d()});
  context.gpio = std::make_shared<InMemoryGpioChip>();
  auto line = make_line_scan_camera(spec("line_camera", "simulated", {}), context);
  auto frame = make_frame_camera(spec("frame_camera", "v4l2", {{"device", "/dev/video0"}}));
  constexpr auto kWidth = milliseconds(20);
  auto trigger = make_trigger_output(spec("trigger", "gpiod", {{"chip", "gpiochip0"}, {"offset", "0"},
                                                               {"pulse_width_us", std::to_string(kWidth.count() * 1000)}}));
  ASSERT_TRUE(line && frame && trigger);
  LineScanConfig lc;
  lc.width = 64;
  lc.lines_per_capture = 10;
  lc.trigger = TriggerSource::kFreeRunning;
  lc.frame_rate_hz = 100;
  FrameCameraConfig fc;
  fc.width = 640;
  fc.height = 480;
  fc.pixel_format = FramePixelFormat::kGrey;
  fc.frame_rate_hz = 30;
  ASSERT_TRUE((*line)->open() && (*line)->configure(lc));
  ASSERT_TRUE((*frame)->open());
  Status configured = (*frame)->configure(fc);
  ASSERT_TRUE(configured) << configured.error().message;
  ASSERT_TRUE((*trigger)->open());
  const std::filesystem::path dir = "/run/lscal_vm_scan";  // tmpfs (the host root is read-only)
  std::filesystem::remove_all(dir);
  ScanDirectory d;
  d.sensor_pixels = 64;
  d.significant_bits = 8;
  d.clock = *lc.scan_line_clock();
  d.chunk_lines = 500;
  auto writer = ScanWriter::create(dir, d);
  ASSERT_TRUE(writer.has_value()) << writer.error().message;
  ScanRecordOptions o;
  o.lines = 2000;
  o.first_trigger = 100;
  o.trigger_every = 200;
  o.chunk_lines = 500;
  o.ring_chunks = 4;
  // vivid drops frames when the guest is starved (48 of 75 came in one run): accept a pulse up to
  // three frame periods from its frame (pulses are 200 ms apart, so the pairing stays unique).
  o.max_frame_skew = std::chrono::milliseconds(100);
  constexpr int kPulses = 10;
  const std::string value = sim_sysfs() + "/sim_gpio0/value";
  ASSERT_EQ(read_file(value), "0");
  Expected<ScanRecordResult> r = Error(ErrorCode::kInternal, "not run");
  bool kept_up = false;
  int seen = 0;
  {
    lscal::testing::LineSampler sampler(value);
    sampler.mark();
    r = record_scan(**line, **frame, **trigger, *writer, o);
    std::this_thread::sleep_for(2 * kWidth);
    kept_up = sampler.saw_every_pulse_of(kWidth);
    seen = sampler.rising();
  }
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->status, "complete");
  EXPECT_TRUE(r->frames_by_timestamp);
  EXPECT_EQ(r->lost_lines(), 0);
  EXPECT_EQ(r->frames, kPulses);
  EXPECT_EQ(r->frames_missing, 0) << ::testing::PrintToString(r->notes);
  EXPECT_LE(r->max_frame_skew_ms, 100.0);
  EXPECT_LE(r->peak_ring, o.ring_chunks);  // bounded: chunks waiting for the disk never exceed the ring
  // Every pulse on the line: exactly kPulses when the sampler kept up, never more.
  EXPECT_EQ((*trigger)->pulses(), static_cast<uint64_t>(kPulses));
  EXPECT_LE(seen, kPulses);
  if (kept_up) {
    EXPECT_EQ(seen, kPulses);
  }
  // The scan: every line where it belongs, each frame tagged with its pulse's line.
  auto scan = load_scan_directory(dir.string());
  ASSERT_TRUE(scan.has_value()) << scan.error().message;
  auto image = read_scan_image(*scan);
  ASSERT_TRUE(image.has_value()) << image.error().message;
  ASSERT_EQ(image->rows, 2000);
  int misplaced = 0;
  for (int i = 0; i < image->rows; ++i) misplaced += lscal::testing::LineIndexRenderer::line_of(image->row(i)) != i;
  EXPECT_EQ(misplaced, 0);
  ASSERT_EQ(scan->triggers.size(), static_cast<size_t>(kPulses));
  for (size_t k = 0; k < scan->triggers.size(); ++k) {
    EXPECT_EQ(scan->triggers[k].line, 100 + 200 * static_cast<int>(k));
    if (k > 0) {
      EXPECT_GT(scan->triggers[k].timestamp_ns, scan->triggers[k - 1].timestamp_ns);
    }
  }
  const CaptureStats stats = (*frame)->stats();
  std::printf("scan in the guest: %d lines in %.2f s, 0 lost; %d/%d pulses seen on gpio-sim (sampler %s); %d frames paired, "
              "largest skew %.1f ms; vivid delivered %llu frames, %llu overflowed; ring peak %zu of %zu; %.1f s in all\n",
              r->lines, r->seconds, seen, kPulses, kept_up ? "kept up" : "stalled", r->frames, r->max_frame_skew_ms,
              static_cast<unsigned long long>(stats.delivered), static_cast<unsigned long long>(stats.overflowed), r->peak_ring,
              o.ring_chunks, std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace lscal::acquire

// Scan acquisition on the simulated rig (acquire/scan_recorder.h): the conveyor's target rendered
// once by issue 13's scan renderer (small_scan_scene: 800 px x 600 lines, frames every 100 lines),
// the simulated line camera streaming it free running, the simulated frame camera triggered over
// the in-memory GPIO. Checked against the rendered truth: every line where it belongs, each loss
// with its line range and cause, each frame at its line, and the motion estimated from the
// recorded scan within 3 sigma of the scene's V.
#include <algorithm>
#include <cmath>
#include <atomic>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "acquire/line_index_renderer.h"
#include "core/file_syscalls.h"
#include "daemon/scan_compare.h"

#include "lscal/acquire/factory.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/line_timeline.h"
#include "lscal/acquire/scan_recorder.h"
#include "lscal/acquire/scan_replay.h"
#include "lscal/acquire/scan_scene_renderer.h"
#include "lscal/acquire/simulated_conveyor.h"
#include "lscal/calib/motion/motion_outputs.h"
#include "lscal/calib/motion/motion_calibration.h"
#include "lscal/calib/session/scan_measurement_io.h"
#include "lscal/calib/session/scan_writer.h"
#include "rig_fixture.h"

namespace lscal::acquire {
namespace {

namespace fs = std::filesystem;

constexpr int kLinesPerBuffer = 8;

const ScanScene& scene() {
  static const ScanScene s = small_scan_scene(ScanTargetKind::kChessboard, 600);
  return s;
}

// Rendered once per process (about a second).
std::shared_ptr<ScanSceneRenderer> conveyor() {
  static const std::shared_ptr<ScanSceneRenderer> r = [] {
    ScanRenderOptions o;
    o.image.seed = 3;
    auto c = ScanSceneRenderer::create(scene(), o);
    EXPECT_TRUE(c.has_value()) << c.error().message;
    return c ? *c : nullptr;
  }();
  return r;
}

using testing::spec;

// The three devices of a scan on the simulated backends, opened and configured (failures are
// reported through EXPECT and leave the struct false).
struct ScanDevices {
  std::unique_ptr<LineScanCameraDevice> line;
  std::unique_ptr<FrameCameraDevice> frame;
  std::unique_ptr<TriggerOutput> trigger;
  explicit operator bool() const { return line && frame && trigger; }
};

ScanDevices open_scan_devices(const BackendContext& context, const LineScanConfig& lc, const FrameCameraConfig& fc,
                              std::map<std::string, std::string> line_settings = {}) {
  auto line = make_line_scan_camera(spec("line_camera", "simulated", std::move(line_settings)), context);
  auto frame = make_frame_camera(spec("frame_camera", "simulated"), context);
  auto trigger = make_trigger_output(spec("trigger", "in_memory", {{"pulse_width_us", "50"}}), context);
  EXPECT_TRUE(line && frame && trigger);
  if (!line || !frame || !trigger) return {};
  ScanDevices d{std::move(*line), std::move(*frame), std::move(*trigger)};
  const bool ok = d.line->open() && d.line->configure(lc) && d.frame->open() && d.frame->configure(fc) && d.trigger->open();
  EXPECT_TRUE(ok);
  return ok ? std::move(d) : ScanDevices{};
}

// The conveyor scene's frame camera, triggered by the pulses.
FrameCameraConfig triggered_scene_frame_camera() {
  FrameCameraConfig fc;
  fc.width = scene().frame_camera.width;
  fc.height = scene().frame_camera.height;
  fc.external_trigger = true;
  return fc;
}

// A scan of the conveyor scene: what scan.json says and how it is recorded, in chunks of 128 lines.
// ring_chunks 8: room for the whole scan, so the disk's speed (three fsyncs per chunk) does not
// decide what these tests see (with 4 chunks of 128 lines at 4000 lines/s this machine's disk fell
// behind: the last 24 lines were lost as "ring full", reported as such).
ScanDirectory scene_scan(const LineClock& clock) {
  ScanDirectory d;
  d.sensor_pixels = scene().geometry.intrinsics.sensor_pixels;
  d.significant_bits = 8;
  d.clock = clock;
  d.board = scene().board;
  d.chunk_lines = 128;
  return d;
}
ScanRecordOptions scene_record_options() {
  ScanRecordOptions o;
  o.lines = scene().lines;
  o.first_trigger = scene().first_trigger;
  o.trigger_every = scene().trigger_every;
  o.chunk_lines = 128;
  o.ring_chunks = 8;
  return o;
}

struct Recorded {
  ScanRecordResult result;
  ScanDirectory scan;
};

// Records the conveyor's scan into DIR; `line_faults`: the simulated line camera's fault plan;
// `before`: run once the writer exists, before the recording (a test's file system fault).
Recorded record(const fs::path& dir, std::map<std::string, std::string> line_faults = {},
                const std::function<void()>& before = {}) {
  BackendContext context;
  context.renderer = conveyor();
  context.scene_operator = std::make_shared<SimulatedOperator>(std::vector<Rigid3d>{Rigid3d()});
  context.gpio = std::make_shared<InMemoryGpioChip>();
  LineScanConfig lc;
  lc.width = scene().geometry.intrinsics.sensor_pixels;
  lc.lines_per_capture = kLinesPerBuffer;
  lc.trigger = TriggerSource::kFreeRunning;
  lc.frame_rate_hz = 500;  // 4000 lines/s
  ScanDevices devices = open_scan_devices(context, lc, triggered_scene_frame_camera(), std::move(line_faults));
  if (!devices) return {};
  auto writer = ScanWriter::create(dir, scene_scan(scene().clock));
  EXPECT_TRUE(writer.has_value()) << writer.error().message;
  if (!writer) return {};
  if (before) before();
  auto r = record_scan(*devices.line, *devices.frame, *devices.trigger, *writer, scene_record_options());
  EXPECT_TRUE(r.has_value()) << r.error().message;
  auto scan = load_scan_directory(dir.string());
  EXPECT_TRUE(scan.has_value()) << scan.error().message;
  return {r ? *r : ScanRecordResult{}, scan ? *scan : ScanDirectory{}};
}

fs::path temp(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / (name + "." + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

TEST(ScanRecorder, OptionsOutsideTheirRangesAreRefusedByName) {
  ScanRecordOptions o;
  EXPECT_TRUE(o.check());
  EXPECT_EQ(o.chunk_compression, 1);
  o.chunk_compression = 10;
  Status s = o.check();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("chunk_compression"), std::string::npos) << s.error().message;
  o.chunk_compression = 0;  // stored: allowed
  EXPECT_TRUE(o.check());
  o.ring_chunks = 0;
  EXPECT_FALSE(o.check());
}

TEST(ScanRecorder, EveryLineAndFrameOfTheConveyorLandsAtItsLineAndEachLossIsNamed) {
  ASSERT_TRUE(conveyor());
  // Buffer 20 never arrives (a frame-id gap: lines 152..159), buffer 40 fails (missing packets: 312..319).
  const fs::path dir = temp("lscal_scan_faults");
  const Recorded r = record(dir, {{"drop_triggers", "20"}, {"fail_triggers", "40"}});
  EXPECT_EQ(r.result.status, "complete");
  ASSERT_EQ(r.result.losses.size(), 2u);
  EXPECT_EQ(r.result.losses[0].first_line, 152);
  EXPECT_EQ(r.result.losses[0].lines, 8);
  EXPECT_EQ(r.result.losses[0].cause, "frame-id gap");
  EXPECT_EQ(r.result.losses[1].first_line, 312);
  EXPECT_EQ(r.result.losses[1].cause, "missing packets");
  EXPECT_EQ(r.result.recorded_lines, 600 - 16);
  EXPECT_LE(r.result.peak_ring, 8u);
  EXPECT_EQ(r.result.frames, 6);
  EXPECT_EQ(r.result.frames_missing, 0);
  // On disk: the same losses, the scan line for line (lost rows 0), the frames at their lines.
  ASSERT_EQ(r.scan.lost.size(), 2u);
  EXPECT_EQ(r.scan.lost[1].first_line, 312);
  EXPECT_TRUE(r.scan.ended);
  EXPECT_EQ(r.scan.lines, 600);
  auto image = read_scan_image(r.scan);
  ASSERT_TRUE(image.has_value()) << image.error().message;
  cv::Mat want = conveyor()->scan().image.clone();
  want.rowRange(152, 160).setTo(0);
  want.rowRange(312, 320).setTo(0);
  EXPECT_EQ(cv::norm(*image, want, cv::NORM_INF), 0.0);
  ASSERT_EQ(r.scan.triggers.size(), 6u);
  for (size_t k = 0; k < r.scan.triggers.size(); ++k) {
    EXPECT_EQ(r.scan.triggers[k].line, conveyor()->scan().frames[k].line);
    EXPECT_GT(r.scan.triggers[k].timestamp_ns, 0);
  }
  fs::remove_all(dir);
}

TEST(ScanRecorder, TheRecordedScanGivesTheConveyorsMotionWithin3Sigma) {
  ASSERT_TRUE(conveyor());
  const fs::path dir = temp("lscal_scan_motion");
  const Recorded r = record(dir);
  ASSERT_EQ(r.result.lost_lines(), 0);
  CalibrationState rig;
  rig.camera.intrinsics = scene().geometry.intrinsics;
  rig.camera.line_from_frame = scene().line_from_frame;
  rig.frame_camera = scene().frame_camera;
  MotionOptions mo;
  auto measured = measure_scan_directory(r.scan, rig, mo);
  ASSERT_TRUE(measured.has_value()) << measured.error().message;
  auto estimates = calibrate_motion(rig, measured->observations, mo, true);
  ASSERT_TRUE(estimates.has_value()) << estimates.error().message;
  const MotionCalibration& joint = estimates->joint;
  ASSERT_TRUE(joint.success) << joint.message;
  for (int i = 0; i < 3; ++i) {
    const double sigma = std::sqrt(joint.covariance(i, i));
    EXPECT_LT(std::abs(joint.geometry.velocity[i] - scene().geometry.velocity[i]), 3 * sigma)
        << "V[" << i << "] " << joint.geometry.velocity[i] << " truth " << scene().geometry.velocity[i] << " sigma " << sigma;
  }
  fs::remove_all(dir);
}

// The disk fills up mid-scan (every write past a byte budget fails with ENOSPC, on the recorder's
// disk thread): the scan ends cleanly — record_scan returns, its status and notes say why and at
// which line — and what was written loads: whole chunks, line for line the conveyor's, every
// frame at its line.
std::atomic<int64_t> g_disk_budget{0};
ssize_t budget_write(int fd, const void* data, size_t size) {
  if (g_disk_budget.fetch_sub(static_cast<int64_t>(size)) < static_cast<int64_t>(size)) {
    errno = ENOSPC;
    return -1;
  }
  return detail::real_file_syscalls().write(fd, data, size);
}

TEST(ScanRecorder, AFullDiskEndsTheScanCleanlyAndWhatWasWrittenLoads) {
  ASSERT_TRUE(conveyor());
  const fs::path dir = temp("lscal_scan_full");
  detail::FileSyscalls table = detail::real_file_syscalls();  // installed by address: outlives `faulty`
  table.write = budget_write;
  std::optional<detail::ScopedFileSyscalls> faulty;
  const Recorded r = record(dir, {}, [&] {
    g_disk_budget = 400000;  // about half of the scan's chunks and frames
    faulty.emplace(table);
  });
  faulty.reset();
  EXPECT_EQ(r.result.status.rfind("failed: ", 0), 0u) << r.result.status;
  bool said_where = false;
  for (const std::string& n : r.result.notes) said_where = said_where || n.find("the scan ended at line") != std::string::npos;
  EXPECT_TRUE(said_where) << ::testing::PrintToString(r.result.notes);
  ASSERT_LT(r.scan.lines, 600);
  EXPECT_EQ(r.scan.lines % 128, 0);
  if (r.scan.lines > 0) {
    auto image = read_scan_image(r.scan);
    ASSERT_TRUE(image.has_value()) << image.error().message;
    EXPECT_EQ(cv::norm(*image, conveyor()->scan().image.rowRange(0, r.scan.lines), cv::NORM_INF), 0.0);
  }
  for (size_t k = 0; k < r.scan.triggers.size(); ++k) EXPECT_EQ(r.scan.triggers[k].line, conveyor()->scan().frames[k].line);
  std::printf("full disk: the scan ended at line %d (%zu frames kept): %s\n", r.scan.lines, r.scan.triggers.size(), r.result.status.c_str());
  fs::remove_all(dir);
}

// --- A belt whose speed varies by +-20 % during the scan: encoder-triggered vs free-running ------
//
// The belt (simulated_conveyor.h) carries the conveyor's scene at a mean 0.8 m/s, i.e. 4000 rows of
// 0.2 mm a second, its speed 0.8 (1 - 0.2 sin(2 pi t / 0.15 s)) m/s: one period over the 600 rows.
// Its encoder pulses every 0.1 mm on the in-memory line "encoder". The belt starts when the line
// camera streams (an operator starts the conveyor once the camera is armed).

constexpr int kDivider = 2;  // encoder pulses per line

double metres_per_row() { return scene().geometry.velocity.norm(); }

BeltMotion belt_motion() {
  BeltMotion m;
  m.speed_m_per_s = 4000 * metres_per_row();
  m.variation = 0.2;
  m.period_s = 600 / 4000.0;
  return m;
}

struct BeltRecorded {
  Recorded recorded;
  std::shared_ptr<SimulatedConveyor> belt;
  int64_t camera_start_ns = 0;  // when the line camera was seen streaming
};

BeltRecorded record_on_belt(const fs::path& dir, bool encoder, std::map<std::string, std::string> line_faults = {}) {
  BeltRecorded out;
  auto gpio = std::make_shared<InMemoryGpioChip>();
  auto belt = SimulatedConveyor::create(belt_motion(), gpio->line("encoder"), metres_per_row() / kDivider);
  EXPECT_TRUE(belt.has_value()) << belt.error().message;
  if (!belt) return out;
  out.belt = *belt;
  BackendContext context;
  context.renderer = std::make_shared<BeltScanRenderer>(conveyor(), out.belt, metres_per_row());
  context.scene_operator = std::make_shared<SimulatedOperator>(std::vector<Rigid3d>{Rigid3d()});
  context.gpio = gpio;
  line_faults["trigger_line"] = "encoder";
  LineScanConfig lc;
  lc.width = scene().geometry.intrinsics.sensor_pixels;
  lc.lines_per_capture = kLinesPerBuffer;
  if (encoder) {
    lc.trigger = TriggerSource::kLine0;
    lc.trigger_selector = TriggerSelector::kLineStart;
    lc.encoder_divider = kDivider;
    lc.encoder_um_per_tick = metres_per_row() / kDivider * 1e6;
  } else {
    lc.trigger = TriggerSource::kFreeRunning;
    lc.frame_rate_hz = 500;  // 4000 lines/s: the belt's mean speed in rows
  }
  ScanDevices devices = open_scan_devices(context, lc, triggered_scene_frame_camera(), std::move(line_faults));
  if (!devices) return out;
  auto clock = lc.scan_line_clock();
  EXPECT_TRUE(clock.has_value()) << clock.error().message;
  if (!clock) return out;
  auto writer = ScanWriter::create(dir, scene_scan(*clock));
  EXPECT_TRUE(writer.has_value()) << writer.error().message;
  if (!writer) return out;
  LineScanCameraDevice& camera = *devices.line;
  std::thread motor([&] {
    while (camera.state() != DeviceState::kStreaming) std::this_thread::sleep_for(std::chrono::microseconds(200));
    out.camera_start_ns = monotonic_now_ns();
    out.belt->start();
  });
  auto r = record_scan(camera, *devices.frame, *devices.trigger, *writer, scene_record_options());
  motor.join();
  out.belt->stop();
  EXPECT_TRUE(r.has_value()) << r.error().message;
  auto scan = load_scan_directory(dir.string());
  EXPECT_TRUE(scan.has_value()) << scan.error().message;
  out.recorded = {r ? *r : ScanRecordResult{}, scan ? *scan : ScanDirectory{}};
  return out;
}

// The rendered row each recorded line equals (rows are unique: each has its own noise), searched
// forward from the previous line's; -1 where none does.
std::vector<int> matched_rows(const cv::Mat& recorded) {
  const cv::Mat& truth = conveyor()->scan().image;
  std::vector<int> rows;
  int from = 0;
  for (int i = 0; i < recorded.rows; ++i) {
    int found = -1;
    for (int r = from; r < std::min(truth.rows, from + 40) && found < 0; ++r)
      if (cv::norm(recorded.row(i), truth.row(r), cv::NORM_INF) == 0) found = r;
    rows.push_back(found);
    if (found >= 0) from = found;
  }
  return rows;
}

TEST(ScanRecorder, EncoderLinesAreEquallySpacedWhileTheBeltSpeedVaries) {
  ASSERT_TRUE(conveyor());
  const fs::path dir = temp("lscal_scan_encoder");
  const BeltRecorded b = record_on_belt(dir, true);
  const Recorded& r = b.recorded;
  ASSERT_EQ(r.result.status, "complete");
  EXPECT_EQ(r.result.lost_lines(), 0);
  EXPECT_EQ(r.result.recorded_lines, 600);
  // One line per kDivider pulses: the belt drove at least that many (it ran on until the camera stopped).
  EXPECT_GE(b.belt->ticks(), static_cast<uint64_t>(kDivider * 600 - 1));
  // scan.json records the encoder, not a line rate.
  EXPECT_EQ(r.scan.clock.kind, LineClock::Kind::kEncoder);
  EXPECT_EQ(r.scan.clock.encoder_divider, kDivider);
  EXPECT_NEAR(r.scan.clock.metres_per_tick, metres_per_row() / kDivider, 1e-12);
  // Every line shows the target at its encoder position: line i is the render's row i, byte for byte.
  auto image = read_scan_image(r.scan);
  ASSERT_TRUE(image.has_value()) << image.error().message;
  EXPECT_EQ(cv::norm(*image, conveyor()->scan().image, cv::NORM_INF), 0.0);
  const std::vector<int> rows = matched_rows(*image);
  int unequal = 0;
  for (size_t i = 1; i < rows.size(); ++i) unequal += rows[i] - rows[i - 1] != 1;
  EXPECT_EQ(unequal, 0);
  // The frames, tagged with their lines, are the target at those lines.
  ASSERT_EQ(r.scan.triggers.size(), 6u);
  EXPECT_EQ(r.result.frames, 6);
  for (size_t k = 0; k < r.scan.triggers.size(); ++k) {
    EXPECT_EQ(r.scan.triggers[k].line, conveyor()->scan().frames[k].line);
    const cv::Mat f = cv::imread((dir / r.scan.triggers[k].frame).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(f.empty());
    EXPECT_EQ(cv::norm(f, conveyor()->scan().frames[k].image, cv::NORM_INF), 0.0) << "frame " << k;
  }
  // The motion calibration of the encoder scan (constant travel per line, as the estimators
  // assume): V within 3 sigma, and the along-track pixel size per encoder pulse within 3 sigma.
  CalibrationState rig;
  rig.camera.intrinsics = scene().geometry.intrinsics;
  rig.camera.line_from_frame = scene().line_from_frame;
  rig.frame_camera = scene().frame_camera;
  MotionOptions mo;
  auto measured = measure_scan_directory(r.scan, rig, mo);
  ASSERT_TRUE(measured.has_value()) << measured.error().message;
  auto estimates = calibrate_motion(rig, measured->observations, mo);
  ASSERT_TRUE(estimates.has_value()) << estimates.error().message;
  const MotionCalibration& joint = estimates->joint;
  ASSERT_TRUE(joint.success) << joint.message;
  for (int i = 0; i < 3; ++i)
    EXPECT_LT(std::abs(joint.geometry.velocity[i] - scene().geometry.velocity[i]), 3 * std::sqrt(joint.covariance(i, i))) << "V[" << i << "]";
  MotionOutputsOptions oo;
  oo.clock = r.scan.clock;
  auto outputs = motion_outputs(joint, oo);
  ASSERT_TRUE(outputs.has_value()) << outputs.error().message;
  // Truth: the target travel between two lines at v0 (linear in u: scan_to_target at rows 0 and 1).
  const double v0 = scene().geometry.intrinsics.v0;
  auto a = scan_to_target(scene().geometry, {0.0, v0});
  auto c = scan_to_target(scene().geometry, {1.0, v0});
  ASSERT_TRUE(a && c);
  const double along_per_pulse_mm = (*c - *a).norm() * 1e3 / kDivider;
  const Quantity& along = outputs->along_track_mm_per_line;
  EXPECT_LT(std::abs(along.value / kDivider - along_per_pulse_mm), 3 * along.sigma / kDivider)
      << along.value / kDivider << " mm per pulse, truth " << along_per_pulse_mm << ", sigma " << along.sigma / kDivider;
  std::printf("encoder scan: along-track %.6f +- %.6f mm per pulse (truth %.6f, %.2f sigma); square pixels at divider %d\n",
              along.value / kDivider, along.sigma / kDivider, along_per_pulse_mm,
              std::abs(along.value / kDivider - along_per_pulse_mm) / (along.sigma / kDivider), outputs->encoder_divider);
  fs::remove_all(dir);
}

TEST(ScanRecorder, FreeRunningLinesFollowTheBeltSpeed) {
  ASSERT_TRUE(conveyor());
  const fs::path dir = temp("lscal_scan_free_belt");
  const BeltRecorded b = record_on_belt(dir, false);
  const Recorded& r = b.recorded;
  ASSERT_EQ(r.result.status, "complete");
  EXPECT_EQ(r.result.lost_lines(), 0);
  EXPECT_EQ(r.scan.clock.kind, LineClock::Kind::kTime);
  EXPECT_DOUBLE_EQ(r.scan.clock.line_rate_hz, 4000);
  EXPECT_EQ(r.result.frames, 6);
  for (size_t k = 0; k < r.scan.triggers.size(); ++k) EXPECT_EQ(r.scan.triggers[k].line, conveyor()->scan().frames[k].line);
  auto image = read_scan_image(r.scan);
  ASSERT_TRUE(image.has_value()) << image.error().message;
  const std::vector<int> rows = matched_rows(*image);
  ASSERT_EQ(static_cast<int>(rows.size()), 600);
  for (size_t i = 0; i < rows.size(); ++i) ASSERT_GE(rows[i], 0) << "line " << i << " is no row of the render";
  // Line i is exposed at the camera's start + i / 4000 s and shows the belt's position then. The
  // belt started a moment after the camera (delta): fit delta, then every line is the nearest row.
  const BeltMotion m = belt_motion();
  auto model = [&](int i, double delta) { return m.position_m(i / 4000.0 - delta) / metres_per_row(); };
  double best_delta = 0, best_err = 1e9;
  auto search = [&](double from, double to, double step, int every) {
    best_err = 1e9;
    for (double delta = from; delta < to; delta += step) {
      double err = 0;
      for (int i = 0; i < 600 && err < best_err; i += every) err = std::max(err, std::abs(rows[i] - model(i, delta)));
      if (err < best_err) best_err = err, best_delta = delta;
    }
  };
  search(-0.005, 0.15, 5e-5, 7);                        // coarse, on every 7th line
  search(best_delta - 2e-4, best_delta + 2e-4, 1e-6, 1);  // fine, on every line
  double worst = 0;
  for (int i = 0; i < 600; ++i) worst = std::max(worst, std::abs(rows[i] - model(i, best_delta)));
  EXPECT_LE(worst, 0.55) << "delta " << best_delta * 1e3 << " ms";
  // The spacing: rows per line over windows of 50 lines follows the speed, from 0.8 to 1.2.
  double low = 9, high = 0;
  for (int i = 0; i + 50 < 600; i += 10) {
    const double spacing = (rows[i + 50] - rows[i]) / 50.0;
    if (rows[i] > 0) low = std::min(low, spacing);
    high = std::max(high, spacing);
  }
  // Both extremes of the speed (at T/4 and 3T/4 after the belt's start) fall inside the scan
  // unless the belt started late (a loaded host: the motor thread saw the camera streaming late).
  if (best_delta < 0.03) {
    EXPECT_LT(low, 0.86);
    EXPECT_GT(high, 1.14);
  } else {
    std::printf("the belt started %.1f ms after the camera: the spacing's extremes are not both in the scan\n", best_delta * 1e3);
  }
  std::printf("free-running scan on the belt: rows per line %.2f .. %.2f over 50-line windows (belt started %.2f ms after the "
              "camera's first line; lines within %.2f rows of the belt's position)\n",
              low, high, best_delta * 1e3, worst);
  fs::remove_all(dir);
}

// --- Replay of an encoder scan (scan_replay.h) ---------------------------------------------------
//
// The belt's encoder scan (above), recorded with a buffer that never came (trigger 20: lines
// 152..159, a frame-id gap) and one that failed (trigger 40: lines 312..319, missing packets),
// replayed through the replay cameras and record_scan with the line camera configured LineStart
// as recorded: no encoder drives it, the recorded line times do. The replay must be the recording
// byte for byte (chunks, frames at their lines, lost ranges, the encoder clock) at the recorded
// pace, and a configuration that is not the recording's is refused by its setting.

// The line camera's configuration as an encoder scan was recorded (record_on_belt), written out
// here; ScanReplaySource::line_config() must give the same.
LineScanConfig recorded_encoder_config(const ScanDirectory& scan) {
  LineScanConfig lc;
  lc.width = scan.sensor_pixels;
  lc.lines_per_capture = kLinesPerBuffer;
  lc.trigger = TriggerSource::kLine0;
  lc.trigger_selector = TriggerSelector::kLineStart;
  lc.encoder_divider = scan.clock.encoder_divider;
  lc.encoder_um_per_tick = scan.clock.metres_per_tick * 1e6;
  return lc;
}

void expect_same_line_config(const LineScanConfig& a, const LineScanConfig& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.lines_per_capture, b.lines_per_capture);
  EXPECT_EQ(a.pixel_format, b.pixel_format);
  EXPECT_EQ(a.trigger, b.trigger);
  EXPECT_EQ(a.trigger_selector, b.trigger_selector);
  EXPECT_EQ(a.encoder_divider, b.encoder_divider);
  EXPECT_EQ(a.encoder_um_per_tick, b.encoder_um_per_tick);
}

struct ReplayRig {
  std::unique_ptr<LineScanCameraDevice> line;
  std::unique_ptr<FrameCameraDevice> frame;
  std::unique_ptr<TriggerOutput> trigger;
};

// The replay cameras of `scan` (buffers of kLinesPerBuffer), the line camera open, the frame camera configured.
ReplayRig replay_rig(const ScanDirectory& scan, int first_trigger, int trigger_every) {
  auto source = ScanReplaySource::from_scan(scan, kLinesPerBuffer, first_trigger, trigger_every);
  EXPECT_TRUE(source.has_value()) << source.error().message;
  if (!source) return {};
  if (scan.clock.kind == LineClock::Kind::kEncoder) expect_same_line_config((*source)->line_config(), recorded_encoder_config(scan));
  BackendContext context;
  context.gpio = std::make_shared<InMemoryGpioChip>();
  context.scan_replay = *source;
  auto line = make_line_scan_camera(spec("line_camera", "replay"), context);
  auto frame = make_frame_camera(spec("frame_camera", "replay"), context);
  auto trigger = make_trigger_output(spec("trigger", "in_memory", {{"pulse_width_us", "50"}}), context);
  EXPECT_TRUE(line && frame && trigger);
  if (!line || !frame || !trigger) return {};
  FrameCameraConfig fc;
  fc.width = (*source)->frame_size().width;
  fc.height = (*source)->frame_size().height;
  fc.external_trigger = true;
  EXPECT_TRUE((*line)->open() && (*frame)->open() && (*frame)->configure(fc) && (*trigger)->open());
  return {std::move(*line), std::move(*frame), std::move(*trigger)};
}

TEST(ScanReplay, AnEncoderScanReplaysThroughLineStartByteForByteAtTheRecordedPace) {
  ASSERT_TRUE(conveyor());
  const fs::path recorded = temp("lscal_scan_encoder_replay");
  const BeltRecorded rec = record_on_belt(recorded, true, {{"drop_triggers", "20"}, {"fail_triggers", "40"}});
  const ScanDirectory& a = rec.recorded.scan;
  ASSERT_EQ(a.clock.kind, LineClock::Kind::kEncoder);
  // The two injected losses (a host too busy for the recording, e.g. under TSan, may add its own).
  const auto lost_at = [&](int line, const char* cause) {
    return std::any_of(a.lost.begin(), a.lost.end(), [&](const ScanLoss& l) { return l.first_line == line && l.cause == cause; });
  };
  ASSERT_TRUE(lost_at(152, "frame-id gap") && lost_at(312, "missing packets")) << a.lost.size() << " lost ranges";
  ASSERT_FALSE(a.triggers.empty());
  // A failed buffer (a camera status) replays as one; every other loss as buffers that never come.
  const auto failed_cause = [](const std::string& cause) {
    for (CaptureStatus st : {CaptureStatus::kMissingPackets, CaptureStatus::kTimeout, CaptureStatus::kSizeMismatch, CaptureStatus::kAborted,
                             CaptureStatus::kFailed})
      if (cause == to_string(st)) return true;
    return false;
  };
  int failed_buffers = 0;
  for (const ScanLoss& l : a.lost) failed_buffers += failed_cause(l.cause) ? l.lines / kLinesPerBuffer : 0;
  const int ok_buffers = (a.lines - a.lost_lines()) / kLinesPerBuffer;
  const LineScanConfig lc = recorded_encoder_config(a);
  auto clock = lc.scan_line_clock();
  ASSERT_TRUE(clock.has_value()) << clock.error().message;
  EXPECT_EQ(clock->kind, LineClock::Kind::kEncoder);
  EXPECT_EQ(clock->encoder_divider, a.clock.encoder_divider);
  EXPECT_NEAR(clock->metres_per_tick, a.clock.metres_per_tick, 1e-9 * a.clock.metres_per_tick);

  // The pace: streamed on its own, no buffer comes before its recorded time after the first
  // (measured from before the camera started; a loaded host only delays them). The belt's speed
  // varied by +-20 %, so a pace of the replay's own (a timer, or all at once) would bring some early.
  {
    ReplayRig rig = replay_rig(a, scene().first_trigger, scene().trigger_every);
    ASSERT_TRUE(rig.line);
    Status configured = rig.line->configure(lc);
    ASSERT_TRUE(configured) << configured.error().message;
    const int64_t t0 = monotonic_now_ns();
    ASSERT_TRUE(rig.line->start());
    int ok = 0, failed = 0, early = 0;
    uint64_t last_sequence = 0;
    double closest_ms = 1e9;
    while (last_sequence < static_cast<uint64_t>(a.lines / kLinesPerBuffer)) {
      auto c = rig.line->next_capture(std::chrono::milliseconds(2000));
      ASSERT_TRUE(c.has_value()) << "after buffer " << last_sequence << ": " << c.error().message;
      const int64_t arrived_ns = monotonic_now_ns() - t0;
      last_sequence = c->sequence;
      if (!c->ok()) {
        ++failed;
        continue;
      }
      ++ok;
      const int64_t recorded_ns = c->host_timestamp_ns - a.chunks.front().first_ns;  // restamped: the recorded time
      early += arrived_ns < recorded_ns;
      closest_ms = std::min(closest_ms, (arrived_ns - recorded_ns) * 1e-6);
    }
    EXPECT_TRUE(rig.line->stop());
    EXPECT_EQ(ok, ok_buffers);  // 600 / 8 - 2 without losses of the host's own: one never came (a gap), one failed
    EXPECT_EQ(failed, failed_buffers);
    EXPECT_EQ(early, 0) << "a buffer came " << -closest_ms << " ms before its recorded time";
    std::printf("replayed encoder: %d buffers over the recorded %.1f ms, none early (closest %.2f ms after its recorded time)\n", ok,
                (a.chunks.back().last_ns - a.chunks.front().first_ns) * 1e-6, closest_ms);
  }

  // Through record_scan: the recording again, byte for byte.
  ReplayRig rig = replay_rig(a, scene().first_trigger, scene().trigger_every);
  ASSERT_TRUE(rig.line);
  ASSERT_TRUE(rig.line->configure(lc));
  const fs::path dir = temp("lscal_scan_encoder_replayed");
  auto writer = ScanWriter::create(dir, a);  // the recorded description: record_scan checks its clock against the camera's
  ASSERT_TRUE(writer.has_value()) << writer.error().message;
  ScanRecordOptions o;
  o.lines = a.lines;
  o.first_trigger = scene().first_trigger;
  o.trigger_every = scene().trigger_every;
  o.chunk_lines = a.chunk_lines;
  o.ring_chunks = 8;
  auto r = record_scan(*rig.line, *rig.frame, *rig.trigger, *writer, o);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->status, "complete");
  EXPECT_EQ(r->frames, static_cast<int>(a.triggers.size()));
  auto b = load_scan_directory(dir.string());
  ASSERT_TRUE(b.has_value()) << b.error().message;
  // A loss of the host's own (the recorder or the disk fell behind) replays as a frame-id gap over
  // the same lines (scan_replay.h): the one cause a replay cannot make again.
  ScanDirectory want = a;
  for (ScanLoss& l : want.lost)
    if (!failed_cause(l.cause)) l.cause = "frame-id gap";
  lscal::testing::expect_same_scan(want, *b);
  EXPECT_EQ(b->clock.kind, LineClock::Kind::kEncoder);
  EXPECT_EQ(b->clock.encoder_divider, a.clock.encoder_divider);
  EXPECT_EQ(b->clock.metres_per_tick, a.clock.metres_per_tick);
  EXPECT_EQ(b->end_status, "complete");
  auto ia = read_scan_image(a), ib = read_scan_image(*b);
  ASSERT_TRUE(ia && ib);
  EXPECT_EQ(cv::norm(*ia, *ib, cv::NORM_INF), 0.0);
  fs::remove_all(dir);
  fs::remove_all(recorded);
}

// A small encoder scan written directly (32 lines of 64 px in chunks of 16, a line every 2 pulses
// of 100 um, one frame at line 8): a configuration that does not replay it is refused at
// configure() by its setting, with the recorded value to give.
TEST(ScanReplay, AConfigurationThatIsNotTheRecordingsIsRefusedByItsSetting) {
  const fs::path dir = temp("lscal_scan_replay_refusals");
  ScanDirectory d;
  d.sensor_pixels = 64;
  d.significant_bits = 8;
  d.clock.kind = LineClock::Kind::kEncoder;
  d.clock.metres_per_tick = 1e-4;
  d.clock.encoder_divider = 2;
  d.chunk_lines = 16;
  {
    auto w = ScanWriter::create(dir, d);
    ASSERT_TRUE(w.has_value()) << w.error().message;
    ASSERT_TRUE(w->add_chunk(0, cv::Mat(16, 64, CV_8UC1, cv::Scalar(1)), 1'000'000, 2'000'000));
    ASSERT_TRUE(w->add_frame(8, cv::Mat(48, 64, CV_8UC1, cv::Scalar(2)), 1'500'000));
    ASSERT_TRUE(w->add_chunk(16, cv::Mat(16, 64, CV_8UC1, cv::Scalar(3)), 3'000'000, 4'000'000));
    ASSERT_TRUE(w->finish("complete"));
  }
  auto scan = load_scan_directory(dir.string());
  ASSERT_TRUE(scan.has_value()) << scan.error().message;
  ReplayRig rig = replay_rig(*scan, 8, 16);
  ASSERT_TRUE(rig.line);
  const auto refused = [&](const LineScanConfig& lc, std::vector<std::string> words) {
    Status s = rig.line->configure(lc);
    ASSERT_FALSE(s) << "accepted: " << words.front();
    for (const std::string& w : words) EXPECT_NE(s.error().message.find(w), std::string::npos) << "'" << w << "' not in: " << s.error().message;
  };
  const LineScanConfig ok = recorded_encoder_config(*scan);
  EXPECT_DOUBLE_EQ(ok.encoder_um_per_tick, 100);
  LineScanConfig free = ok;
  free.trigger_selector = TriggerSelector::kFrameStart;
  free.trigger = TriggerSource::kFreeRunning;
  refused(free, {"setting 'trigger_selector'", "encoder clock", "LineStart", "encoder_divider 2", "encoder_um_per_tick 100"});
  LineScanConfig divider = ok;
  divider.encoder_divider = 1;
  refused(divider, {"setting 'encoder_divider'", "every 1 encoder pulses", "the recording every 2", "set encoder_divider 2"});
  LineScanConfig travel = ok;
  travel.encoder_um_per_tick = 50;
  refused(travel, {"setting 'encoder_um_per_tick'", "50 um", "set encoder_um_per_tick 100"});
  LineScanConfig buffers = ok;
  buffers.lines_per_capture = 16;
  refused(buffers, {"setting 'lines_per_capture'", "set lines_per_capture 8"});
  EXPECT_EQ(rig.line->state(), DeviceState::kOpen);  // refused: not configured
  EXPECT_TRUE(rig.line->configure(ok));
  // The same scan as if recorded free running (a time clock): LineStart is refused, free running taken.
  ScanDirectory timed = *scan;
  timed.clock = LineClock{};
  timed.clock.kind = LineClock::Kind::kTime;
  timed.clock.line_rate_hz = 4000;
  ReplayRig time_rig = replay_rig(timed, 8, 16);
  ASSERT_TRUE(time_rig.line);
  Status s = time_rig.line->configure(ok);
  ASSERT_FALSE(s);
  for (const char* w : {"setting 'trigger_selector'", "time clock", "4000 lines/s", "FreeRunning"})
    EXPECT_NE(s.error().message.find(w), std::string::npos) << "'" << w << "' not in: " << s.error().message;
  LineScanConfig running = ok;
  running.trigger_selector = TriggerSelector::kFrameStart;
  running.trigger = TriggerSource::kFreeRunning;
  EXPECT_TRUE(time_rig.line->configure(running));
  auto timed_source = ScanReplaySource::from_scan(timed, kLinesPerBuffer, 8, 16);
  ASSERT_TRUE(timed_source.has_value());
  const LineScanConfig timed_config = (*timed_source)->line_config();  // free running at the recorded 4000 lines/s
  EXPECT_EQ(timed_config.trigger, TriggerSource::kFreeRunning);
  EXPECT_EQ(timed_config.trigger_selector, TriggerSelector::kFrameStart);
  EXPECT_DOUBLE_EQ(timed_config.frame_rate_hz * timed_config.lines_per_capture, 4000);
  EXPECT_TRUE(time_rig.line->configure(timed_config));
  fs::remove_all(dir);
}

// LineIndexRenderer's lines served in order with each line's exposure time kept (the simulated
// line camera gives them: lines_at): the truth of which line was exposed when.
class ExposureTimedLines final : public SceneRenderer {
 public:
  ExposureTimedLines(int width, int frame_width, int frame_height) : lines_(width, frame_width, frame_height) {}
  Expected<cv::Mat> render_line(const Rigid3d& pose, int lines) override { return lines_.render_line(pose, lines); }
  Expected<cv::Mat> render_frame(const Rigid3d& pose) override { return lines_.render_frame(pose); }
  std::optional<Expected<cv::Mat>> moving_frame(uint64_t trigger_sequence) override { return lines_.moving_frame(trigger_sequence); }
  std::optional<Expected<cv::Mat>> lines_at(const std::vector<int64_t>& exposure_ns) override {
    std::lock_guard lock(mutex_);
    times_.insert(times_.end(), exposure_ns.begin(), exposure_ns.end());
    return lines_.moving_lines(++captures_, static_cast<int>(exposure_ns.size()));
  }
  // The (fractional) line exposed at t_ns, between the two lines exposed around it; nullopt outside.
  std::optional<double> line_at(int64_t t_ns) const {
    std::lock_guard lock(mutex_);
    auto it = std::upper_bound(times_.begin(), times_.end(), t_ns);
    if (it == times_.begin() || it == times_.end()) return std::nullopt;
    const size_t i = static_cast<size_t>(it - times_.begin()) - 1;
    return static_cast<double>(i) + static_cast<double>(t_ns - times_[i]) / static_cast<double>(times_[i + 1] - times_[i]);
  }

 private:
  lscal::testing::LineIndexRenderer lines_;
  mutable std::mutex mutex_;
  std::vector<int64_t> times_;
  uint64_t captures_ = 0;
};

TEST(ScanRecorder, AStreamingFrameCameraIsPairedByTimestampAtTheLineExposedAtItsTime) {
  // No trigger input on the frame camera (a V4L2 camera): it streams at 200 frames/s, and each
  // pulse gets the frame nearest its rising edge; the frame records the (fractional) line exposed
  // at its own time. Lines carry their index; their exposure times are the truth.
  const fs::path dir = temp("lscal_scan_stream_frames");
  BackendContext context;
  auto truth = std::make_shared<ExposureTimedLines>(64, 80, 60);
  context.renderer = truth;
  context.scene_operator = std::make_shared<SimulatedOperator>(std::vector<Rigid3d>{Rigid3d()});
  context.gpio = std::make_shared<InMemoryGpioChip>();
  LineScanConfig lc;
  lc.width = 64;
  lc.lines_per_capture = 10;
  lc.trigger = TriggerSource::kFreeRunning;
  lc.frame_rate_hz = 200;  // 2000 lines/s
  FrameCameraConfig fc;
  fc.width = 80;
  fc.height = 60;
  fc.frame_rate_hz = 200;
  // The line camera delivers a buffer 3 ms after its last line (and the host adds its delays).
  ScanDevices devices = open_scan_devices(context, lc, fc, {{"latency_ms", "3"}});
  ASSERT_TRUE(devices);
  ScanDirectory d;
  d.sensor_pixels = 64;
  d.significant_bits = 8;
  d.clock = *lc.scan_line_clock();
  d.chunk_lines = 200;
  auto writer = ScanWriter::create(dir, d);
  ASSERT_TRUE(writer.has_value()) << writer.error().message;
  ScanRecordOptions o;
  o.lines = 1000;
  o.first_trigger = 50;
  o.trigger_every = 100;
  o.chunk_lines = 200;
  o.line_latency = std::chrono::milliseconds(3);
  auto r = record_scan(*devices.line, *devices.frame, *devices.trigger, *writer, o);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->status, "complete");
  EXPECT_TRUE(r->frames_by_timestamp);
  EXPECT_EQ(r->lost_lines(), 0);
  EXPECT_EQ(r->frames, 10);
  EXPECT_EQ(r->frames_missing, 0) << ::testing::PrintToString(r->notes);
  // Nearest of frames 5 ms apart: at most 2.5 ms from the pulse.
  EXPECT_LE(r->max_frame_skew_ms, 2.6);
  auto scan = load_scan_directory(dir.string());
  ASSERT_TRUE(scan.has_value()) << scan.error().message;
  auto image = read_scan_image(*scan);
  ASSERT_TRUE(image.has_value()) << image.error().message;
  ASSERT_EQ(image->rows, 1000);
  for (int i = 0; i < image->rows; ++i) ASSERT_EQ(lscal::testing::LineIndexRenderer::line_of(image->row(i)), i) << "line " << i;
  // Each frame tagged with its pulse's line, its time the nearest to that pulse's rising edge.
  const std::vector<GpioEdge> edges = context.gpio->line("trigger")->edges();
  std::vector<int64_t> rising;
  for (const GpioEdge& e : edges)
    if (e.level) rising.push_back(e.timestamp_ns);
  ASSERT_EQ(rising.size(), 10u);
  ASSERT_EQ(scan->triggers.size(), 10u);
  EXPECT_EQ(scan->frame_pairing(), ScanTrigger::Pairing::kTimestamp);
  EXPECT_NEAR(scan->max_frame_skew_ms(), r->max_frame_skew_ms, 1e-6);
  double worst = 0, worst_tag = 0;
  for (size_t k = 0; k < scan->triggers.size(); ++k) {
    const ScanTrigger& t = scan->triggers[k];
    EXPECT_EQ(t.line, 50 + 100 * static_cast<int>(k));
    EXPECT_LE(std::abs(t.skew_ms), 2.6) << "frame " << k;  // the nearest of frames 5 ms apart to its pulse
    EXPECT_EQ(t.paired, ScanTrigger::Pairing::kTimestamp);
    // The pulse's time is taken just before its edge is driven (TriggerPulse::rising_edge_ns): the
    // recorded skew is the edge's plus that delay, microseconds on an idle machine, a preempted
    // thread's more (0.015 ms seen under ASan in ctest).
    const double edge_skew_ms = (t.timestamp_ns - rising[k]) * 1e-6;
    EXPECT_GE(t.skew_ms, edge_skew_ms - 1e-6) << "frame " << k;
    EXPECT_LT(t.skew_ms - edge_skew_ms, 5.0) << "frame " << k;
    // The line exposed at the frame's time, from the buffers' arrivals alone: within half a line
    // (0.25 ms at 2000 lines/s; the pulse's line is up to 5 lines, the skew, away).
    const std::optional<double> exposed = truth->line_at(t.timestamp_ns);
    ASSERT_TRUE(exposed && t.exposure_line) << "frame " << k;
    EXPECT_NEAR(*t.exposure_line, *exposed, 0.5) << "frame " << k;
    EXPECT_DOUBLE_EQ(t.motion_line(), *t.exposure_line);
    worst = std::max(worst, std::abs(*t.exposure_line - *exposed));
    worst_tag = std::max(worst_tag, std::abs(t.line - *exposed));
  }
  EXPECT_NEAR(r->max_exposure_offset_lines, worst_tag, 0.5 + 1e-9);
  std::printf("streaming frames: exposure lines within %.3f lines of the truth (the pulses' lines within %.2f)\n", worst, worst_tag);
  fs::remove_all(dir);
}

// LineTimeline without the camera's stamps on a host clock: 100 buffers of 8 lines exposed on a
// steady clock (2000 lines/s), arriving 1 ms after their last line plus a delay of up to 15 ms
// (every third on time, bursts of late ones), a few lost. Stamps on the camera's own clock (an
// offset of its own) and arrivals alone both give the line exposed at an instant within 0.05 line;
// an instant past the stream's end by more than a buffer has none.
TEST(LineTimeline, LateBuffersDoNotMoveTheLinesExposedAtAnInstant) {
  constexpr int64_t kLineNs = 500'000, kLatencyNs = 1'000'000, kStart = 5'000'000'000;
  LineTimeline own_clock(kLatencyNs, kLineNs), arrivals(kLatencyNs, kLineNs);
  cv::RNG rng(7);
  for (int b = 0; b < 100; ++b) {
    if (b == 40 || b == 41 || b == 70) continue;  // lost buffers: a gap in the lines
    const int last = 8 * b + 7;
    const int64_t exposed = kStart + last * kLineNs;
    const int64_t delay = b % 3 == 0 ? 0 : static_cast<int64_t>(rng.uniform(0.0, 15e6));
    own_clock.add(last, exposed + kLatencyNs + delay, exposed - 123'456'789);
    arrivals.add(last, exposed + kLatencyNs + delay);
  }
  EXPECT_TRUE(own_clock.uses_device_timestamps());
  EXPECT_FALSE(own_clock.uses_host_clock_timestamps());
  EXPECT_FALSE(arrivals.uses_device_timestamps());
  for (double truth : {30.25, 100.0, 333.3, 326.5, 563.9, 700.0}) {
    const int64_t t = kStart + static_cast<int64_t>(truth * kLineNs);
    EXPECT_EQ(own_clock.covers(t), truth < 600) << truth;  // 16 buffers after it
    const std::optional<double> a = own_clock.line_at(t, 8), b = arrivals.line_at(t, 8);
    ASSERT_TRUE(a && b) << truth;
    EXPECT_NEAR(*a, truth, 0.05) << "camera clock";
    EXPECT_NEAR(*b, truth, 0.05) << "arrivals";
  }
  // The stream's ends: one buffer's worth beyond its last line is extrapolated, more is not.
  EXPECT_NEAR(own_clock.line_at(kStart + 803 * kLineNs, 8).value_or(-1), 803, 0.05);
  EXPECT_FALSE(own_clock.line_at(kStart + 830 * kLineNs, 8).has_value());
  EXPECT_FALSE(arrivals.line_at(kStart + 830 * kLineNs, 8).has_value());
  EXPECT_FALSE(LineTimeline().line_at(kStart, 8).has_value());  // no buffers: no line
}

TEST(ScanRecorder, RefusesAScanWhoseLineClockIsNotTheCameras) {
  BackendContext context;
  context.renderer = std::make_shared<lscal::testing::LineIndexRenderer>(64, 80, 60);
  context.scene_operator = std::make_shared<SimulatedOperator>(std::vector<Rigid3d>{Rigid3d()});
  context.gpio = std::make_shared<InMemoryGpioChip>();
  LineScanConfig lc;
  lc.width = 64;
  lc.trigger = TriggerSource::kLine0;
  lc.trigger_selector = TriggerSelector::kLineStart;
  lc.encoder_divider = 4;
  FrameCameraConfig fc;
  fc.external_trigger = true;
  ScanDevices devices = open_scan_devices(context, lc, fc, {{"trigger_line", "encoder"}});
  ASSERT_TRUE(devices);
  for (int divider : {0, 3}) {  // 0: a time clock
    const fs::path dir = temp("lscal_scan_clock_" + std::to_string(divider));
    ScanDirectory d;
    d.sensor_pixels = 64;
    d.significant_bits = 8;
    d.clock.kind = divider == 0 ? LineClock::Kind::kTime : LineClock::Kind::kEncoder;
    d.clock.line_rate_hz = 1000;
    d.clock.metres_per_tick = 1e-5;
    d.clock.encoder_divider = std::max(divider, 1);
    auto writer = ScanWriter::create(dir, d);
    ASSERT_TRUE(writer.has_value()) << writer.error().message;
    auto r = record_scan(*devices.line, *devices.frame, *devices.trigger, *writer, ScanRecordOptions{});
    ASSERT_FALSE(r.has_value());
    for (const char* word : {"line_camera (simulated)", "every 4 encoder pulses", "line_clock", divider == 0 ? "a time clock" : "divider 3"})
      EXPECT_NE(r.error().message.find(word), std::string::npos) << "'" << word << "' not in: " << r.error().message;
    EXPECT_EQ(devices.line->state(), DeviceState::kConfigured);  // refused before anything started
    fs::remove_all(dir);
  }
}

}  // namespace
}  // namespace lscal::acquire

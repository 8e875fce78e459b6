// Scan acquisition on the simulated rig (acquire/scan_recorder.h): the conveyor's target rendered
// once by issue 13's scan renderer (small_scan_scene: 800 px x 600 lines, frames every 100 lines),
// the simulated line camera streaming it free running, the simulated frame camera triggered over
// the in-memory GPIO. Checked against the rendered truth: every line where it belongs, each loss
// with its line range and cause, each frame at its line, and the motion estimated from the
// recorded scan within 3 sigma of the scene's V.
#include <cmath>
#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>

#include <gtest/gtest.h>

#include "core/file_syscalls.h"

#include "lscal/acquire/factory.h"
#include "lscal/acquire/in_memory_gpio.h"
#include "lscal/acquire/scan_recorder.h"
#include "lscal/acquire/scan_scene_renderer.h"
#include "lscal/calib/motion/motion_calibration.h"
#include "lscal/calib/session/scan_measurement_io.h"
#include "lscal/calib/session/scan_writer.h"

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

BackendSpec spec(const std::string& role, const std::string& backend, std::map<std::string, std::string> settings = {}) {
  return {role, backend, Settings(role + " (" + backend + ")", std::move(settings))};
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
  auto line = make_line_scan_camera(spec("line_camera", "simulated", line_faults), context);
  auto frame = make_frame_camera(spec("frame_camera", "simulated"), context);
  auto trigger = make_trigger_output(spec("trigger", "in_memory", {{"pulse_width_us", "50"}}), context);
  EXPECT_TRUE(line && frame && trigger);
  if (!line || !frame || !trigger) return {};
  LineScanConfig lc;
  lc.width = scene().geometry.intrinsics.sensor_pixels;
  lc.lines_per_capture = kLinesPerBuffer;
  lc.trigger = TriggerSource::kFreeRunning;
  lc.frame_rate_hz = 500;  // 4000 lines/s
  FrameCameraConfig fc;
  fc.width = scene().frame_camera.width;
  fc.height = scene().frame_camera.height;
  fc.external_trigger = true;
  EXPECT_TRUE((*line)->open() && (*line)->configure(lc));
  EXPECT_TRUE((*frame)->open() && (*frame)->configure(fc));
  EXPECT_TRUE((*trigger)->open());
  ScanDirectory d;
  d.sensor_pixels = lc.width;
  d.significant_bits = 8;
  d.clock = scene().clock;
  d.board = scene().board;
  d.chunk_lines = 128;
  auto writer = ScanWriter::create(dir, d);
  EXPECT_TRUE(writer.has_value()) << writer.error().message;
  if (!writer) return {};
  ScanRecordOptions o;
  o.lines = scene().lines;
  o.first_trigger = scene().first_trigger;
  o.trigger_every = scene().trigger_every;
  o.chunk_lines = 128;
  // Room for the whole scan: the disk's speed (three fsyncs per chunk) must not decide what these
  // tests see. (With 4 chunks of 128 lines at 4000 lines/s this machine's disk fell behind: the
  // last 24 lines were lost as "ring full", reported as such.)
  o.ring_chunks = 8;
  if (before) before();
  auto r = record_scan(**line, **frame, **trigger, *writer, o);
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

}  // namespace
}  // namespace lscal::acquire

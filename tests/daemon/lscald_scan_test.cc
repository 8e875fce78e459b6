// lscald's scan with a frame camera that has no trigger input (issue 14): on the simulated rig the
// frame camera runs free (external_trigger: false, as a V4L2 camera does) while the conveyor carries
// the chessboard past at 0.8 m/s; each pulse is paired with the frame nearest it in time
// (scan.max_frame_skew_ms), each frame is recorded at its pulse's line with the scan line exposed at
// its own time (exposure_line), and the scan's motion is checked at once through a rig file holding
// the simulated truth's static calibration: usable, V within 3 sigma plus 0.1 % of |V| of the
// conveyor's (the simulator's warped frames, below), the notes saying how the frames were paired. The same scan stores its chunks uncompressed (scan.chunk_compression 0) and they load; the
// reply and the journal line carry the line camera's transport counters.
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "daemon_fixture.h"
#include "lscal/calib/model/pattern.h"
#include "lscal/calib/session/rig_file.h"
#include "lscal/calib/session/scan_directory.h"
#include "lscal/daemon/config.h"
#include "lscal/daemon/rig_devices.h"
#include "process_fixture.h"

namespace lscal::daemon {
namespace {

using testing::ctl;
using testing::DaemonProcess;
using testing::ProcessRun;
using testing::reply_of;
using testing::run;
using testing::ScratchDir;
using testing::write_simulated_config;

constexpr double kFrameRateHz = 100.0;  // the streaming frame camera: 10 ms between frames
constexpr double kMaxSkewMs = 6.0;      // more than half a frame period: every pulse finds one

// The rig file of the simulated truth with its static calibration (what a static session would
// have stored), so that the scan's motion is checked at once, without the static poses first.
void write_calibrated_rig(const std::filesystem::path& config_path) {
  auto config = load_daemon_config(config_path);
  ASSERT_TRUE(config) << config.error().message;
  auto pattern = load_pattern(config->pattern_file.string());
  ASSERT_TRUE(pattern) << pattern.error().message;
  const SimulatedRig truth = simulated_truth(config->simulation, *pattern);
  RigFile rig = simulated_rig_file(truth, config->rig_id);
  RigCalibration c;
  c.camera = truth.line_camera;
  c.f_stddev_px = 0.5;
  c.v0_stddev_px = 0.5;
  c.session = "truth";
  c.calibrated_utc = "2026-12-24T00:00:00Z";
  rig.calibration = c;
  std::ofstream(config->rig_file) << rig_to_yaml(rig);
}

TEST(LscaldScan, StreamingFrameCameraPairedByTimestampStoredChunksAndTransportCounters) {
  ScratchDir dir("streamscan");
  const auto config = write_simulated_config(dir.path(), [](YAML::Node& n) {
    n["devices"]["frame_camera"]["external_trigger"] = false;
    n["devices"]["frame_camera"]["frame_rate_hz"] = kFrameRateHz;
    n["capture"]["frame_sync"] = "free_running";
    n["scan"]["max_frame_skew_ms"] = kMaxSkewMs;
    n["scan"]["chunk_compression"] = 0;
  });
  write_calibrated_rig(config);
  const auto log = dir.path() / "d.log";
  DaemonProcess d(config, log);
  const auto socket = dir.path() / "lscald.sock";
  ASSERT_TRUE(d.wait_ready(socket)) << testing::read_text(log);
  ASSERT_EQ(run(ctl(socket) + "new-session scan1").exit_code, 0);

  const auto t0 = std::chrono::steady_clock::now();
  ProcessRun r = run(ctl(socket) + "scan");
  const double scan_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 5) << r.output;
  const auto scan = reply_of(r)["result"];
  ASSERT_TRUE(scan.contains("status")) << r.output;
  EXPECT_EQ(scan["status"], "complete") << scan.dump();
  EXPECT_EQ(scan["lines"], 600);
  EXPECT_EQ(scan["lost_lines"], 0) << scan["losses"].dump();
  EXPECT_TRUE(scan["loss_advice"].empty()) << scan["loss_advice"].dump();
  EXPECT_EQ(scan["frames"], 6);
  EXPECT_EQ(scan["frames_missing"], 0) << scan["notes"].dump();
  EXPECT_TRUE(scan["frames_by_timestamp"].get<bool>());
  const double skew_ms = scan["max_frame_skew_ms"];
  EXPECT_GT(skew_ms, 0.0);
  EXPECT_LE(skew_ms, kMaxSkewMs);
  EXPECT_TRUE(scan["frames_at_exposure_lines"].get<bool>());
  const double offset_lines = scan["max_exposure_offset_lines"];
  EXPECT_GT(offset_lines, 0.0);

  // The transport counters: every buffer of the scan completed (the simulated conveyor's 600 lines
  // in the line camera's buffers), none failed, nothing missing.
  const auto t = scan["transport"];
  const int per_buffer = YAML::LoadFile(config.string())["devices"]["line_camera"]["lines_per_capture"].as<int>();
  EXPECT_GE(t["completed_buffers"].get<int>(), 600 / per_buffer) << t.dump();
  EXPECT_EQ(t["failures"], 0) << t.dump();
  EXPECT_EQ(t["underruns"], 0) << t.dump();
  EXPECT_EQ(t["missing_packets"], 0) << t.dump();
  for (const char* key : {"missing_frames", "resend_requests", "resent_packets", "socket_drops", "stream_thread", "receive_path"})
    EXPECT_TRUE(t.contains(key)) << key;
  // The journal line says the same in one line.
  const std::string summary = scan["summary"];
  EXPECT_NE(summary.find("paired by timestamp (largest skew"), std::string::npos) << summary;
  EXPECT_NE(summary.find(std::to_string(t["completed_buffers"].get<int>()) + " buffers, 0 failed, 0 underruns"), std::string::npos)
      << summary;
  const std::string journal = testing::read_text(log);
  EXPECT_NE(journal.find("lscald: " + summary), std::string::npos) << journal;

  // The recorded scan: frames at their pulses' lines, each with its exposure time; the chunks
  // stored (zlib level 0: no smaller than the raw lines) and they load as the 600 lines.
  auto recorded = load_scan_directory((dir.path() / "sessions/scan1/scans/s001").string());
  ASSERT_TRUE(recorded) << recorded.error().message;
  ASSERT_EQ(recorded->triggers.size(), 6u);
  EXPECT_EQ(recorded->frame_pairing(), ScanTrigger::Pairing::kTimestamp);
  EXPECT_NEAR(recorded->max_frame_skew_ms(), skew_ms, 1e-9);
  for (size_t k = 0; k < recorded->triggers.size(); ++k) {
    const ScanTrigger& trigger = recorded->triggers[k];
    EXPECT_EQ(trigger.line, 50 + 100 * static_cast<int>(k));
    EXPECT_GT(trigger.timestamp_ns, 0);
    EXPECT_EQ(trigger.paired, ScanTrigger::Pairing::kTimestamp);
    ASSERT_TRUE(trigger.exposure_line) << "frame " << k;
    EXPECT_LE(std::abs(*trigger.exposure_line - trigger.line), offset_lines + 1e-9) << "frame " << k;
  }
  ASSERT_FALSE(recorded->chunks.empty());
  for (const ScanChunk& c : recorded->chunks) {
    const auto bytes = std::filesystem::file_size(recorded->path(c.file));
    EXPECT_GE(bytes, static_cast<uintmax_t>(c.lines) * static_cast<uintmax_t>(recorded->sensor_pixels)) << c.file << " is compressed";
  }
  auto image = read_scan_image(*recorded);
  ASSERT_TRUE(image) << image.error().message;
  EXPECT_EQ(image->rows, 600);
  EXPECT_EQ(image->cols, recorded->sensor_pixels);

  // The frames in time: each within the scan's stream (from its first chunk's first line to its
  // last chunk's last), in pulse order.
  for (size_t k = 1; k < recorded->triggers.size(); ++k)
    EXPECT_GT(recorded->triggers[k].timestamp_ns, recorded->triggers[k - 1].timestamp_ns) << "frame " << k;
  EXPECT_GE(recorded->triggers.front().timestamp_ns, recorded->chunks.front().first_ns - static_cast<int64_t>(kMaxSkewMs * 1e6));
  EXPECT_LE(recorded->triggers.back().timestamp_ns, recorded->chunks.back().last_ns + static_cast<int64_t>(kMaxSkewMs * 1e6));

  // The motion check ran through the rig file's calibration, the frames at their exposure lines
  // (the frame camera exposes on its own clock: a frame is up to the skew, plus the stream's
  // latency, off its pulse's line; at the conveyor's 0.8 m/s that is millimetres): usable, V within
  // 3 sigma of the conveyor's, and the notes say how the frames were paired.
  const auto motion = scan["motion"];
  EXPECT_EQ(motion["triggers"], 6);
  const std::string notes = motion["notes"].dump();
  EXPECT_NE(notes.find("paired with the pulses by timestamp"), std::string::npos) << motion.dump();
  EXPECT_NE(notes.find("at the scan line exposed at its own time"), std::string::npos) << motion.dump();
  EXPECT_TRUE(motion["usable"].get<bool>()) << motion.dump();
  const auto truth = reply_of(run(ctl(socket) + "status"))["result"]["truth"]["conveyor"];
  ASSERT_TRUE(truth.contains("velocity_mm_per_line")) << truth.dump();
  EXPECT_NEAR(truth["speed_m_per_s"].get<double>(), 0.8, 1e-9);
  // The simulated streaming frame is the nearest rendered trigger frame warped to its line
  // (ScanSceneRenderer::frame_at_line), which the joint V's sigma (a few 1e-5 of |V|) does not cover:
  // V within 3 sigma plus 0.1 % of |V| (measured in 13 runs: 0.6 to 9.6 sigma, at most 0.05 % of
  // |V|, the more the farther the frames from their trigger lines; docs/daemon.md "Scans").
  ASSERT_TRUE(motion.contains("velocity_mm_per_line")) << motion.dump();
  const auto& tv = truth["velocity_mm_per_line"];
  const double speed = std::hypot(tv[0].get<double>(), tv[1].get<double>(), tv[2].get<double>());
  double worst_sigmas = 0;
  for (int i = 0; i < 3; ++i) {
    const double v = motion["velocity_mm_per_line"][i]["value"], sigma_v = motion["velocity_mm_per_line"][i]["sigma"];
    const double off = std::abs(v - tv[i].get<double>());
    EXPECT_LT(off, 3 * sigma_v + 1e-3 * speed) << "V[" << i << "] " << v << " +- " << sigma_v << ", truth " << tv[i];
    worst_sigmas = std::max(worst_sigmas, off / sigma_v);
  }
  // The frames at their exposure lines lie on one constant velocity (at their pulses' lines they
  // are up to the skew plus the stream's latency off it: the target "rotates" by a degree).
  EXPECT_LT(motion["frame_rms_px"].get<double>(), 0.1) << motion.dump();
  const double frame_rms_px = motion["frame_rms_px"];
  std::printf("streaming frame camera at %.0f frames/s, 0.8 m/s: scan request %.2f s (conveyor render and motion check included), "
              "largest skew %.2f ms, exposure lines up to %.1f lines from the pulses', frames %.3f px RMS off one constant velocity, "
              "V within %.2f sigma, usable %s: %s\n",
              kFrameRateHz, scan_s, skew_ms, offset_lines, frame_rms_px, worst_sigmas, motion["usable"].get<bool>() ? "yes" : "no",
              motion["advice"].get<std::string>().c_str());
  EXPECT_EQ(d.stop(), 0);
}

}  // namespace
}  // namespace lscal::daemon
